from __future__ import annotations

import pytest

import colloidem as cd


@pytest.fixture
def water20() -> cd.Water:
    return cd.Water(celsius=20, salt_molar=0.1)
