//! A transient step allocates nothing (DESIGN "no allocation in the step"): a counting
//! global allocator around repeated coupled steps (particle fields set every step, so
//! the operators and multigrid hierarchies are rebuilt each time), serial and parallel.
//! Only allocations made on the measuring pool's own threads count: the test harness
//! (e.g. its "running for over 60 seconds" notice on a loaded machine) allocates on
//! other threads while the window is open, and that is not the solver's doing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, PorousZone, Schedule};

struct Counting;

static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Set on the worker threads of the pool under measurement.
    static MEASURED: Cell<bool> = const { Cell::new(false) };
}

fn measured_thread() -> bool {
    MEASURED.try_with(Cell::get).unwrap_or(false)
}

// SAFETY: forwards to the system allocator, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ON.load(Ordering::Relaxed) && measured_thread() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn solver(cells: [usize; 3]) -> FluidSolver {
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(60e-6, 20e-6, 20e-6),
        cells,
        [false, false, true],
    )
    .unwrap();
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0)
        .with_boundary(Boundary::PressureInlet {
            face: Face::XMinus,
            pressure: Schedule::new(vec![0.0, 1e-4], vec![10.0, 100.0]).unwrap(),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_porous(PorousZone {
            lo: Vec3::new(30e-6, -1.0, -1.0),
            hi: Vec3::new(35e-6, 1.0, 1.0),
            resistance: 1e8,
        });
    FluidSolver::new(cfg, &[]).unwrap()
}

#[test]
fn coupled_steps_do_not_allocate() {
    for (cells, threads) in [([12, 4, 4], 1), ([48, 24, 24], 2)] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.broadcast(|_| MEASURED.set(true));
        pool.install(|| {
            let mut s = solver(cells);
            let n = s.grid().len();
            let mut eps = vec![1.0; n];
            let k = vec![1e5; n];
            let up = vec![Vec3::new(1e-4, 0.0, 0.0); n];
            let mut t = 0.0;
            s.set_particle_fields(&eps, &k, &up).unwrap();
            s.step(1e-6, t).unwrap();
            t += 1e-6;
            ON.store(true, Ordering::SeqCst);
            for step in 0..3 {
                eps[step] = 0.9;
                s.set_particle_fields(&eps, &k, &up).unwrap();
                s.step(1e-6, t).unwrap();
                t += 1e-6;
            }
            ON.store(false, Ordering::SeqCst);
        });
        pool.broadcast(|_| MEASURED.set(false));
        let count = COUNT.swap(0, Ordering::SeqCst);
        eprintln!("{cells:?} on {threads} thread(s): {count} allocations in 3 steps");
        assert_eq!(count, 0, "{cells:?}");
    }
}
