//! `Anfis::eval` must not allocate: counted with a wrapping global allocator
//! (per thread, so the test harness's own threads do not interfere).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use railcosim_anfis::benchmarks::reference_model_27;
use railcosim_anfis::EvalScratch;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// const-initialised thread-local `Cell`, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn eval_allocates_nothing_once_the_scratch_is_sized() {
    let model = reference_model_27();
    let inputs: Vec<[f64; 3]> = (0..500)
        .map(|i| {
            let t = i as f64 * 0.01;
            [t.sin(), (1.3 * t).cos(), 2.0 * t - 5.0]
        })
        .collect();

    // A scratch from the model: no allocation at all in the loop.
    let mut scratch = model.scratch();
    let before = allocations();
    let mut acc = 0.0;
    for x in &inputs {
        acc += model.eval(x, &mut scratch);
    }
    assert_eq!(allocations(), before, "eval allocated");
    assert!(acc.is_finite());

    // A default (empty) scratch grows on the first call only.
    let mut grow = EvalScratch::default();
    let before = allocations();
    let first = model.eval(&inputs[0], &mut grow);
    let after_first = allocations();
    assert!(after_first > before);
    for x in &inputs {
        model.eval(x, &mut grow);
    }
    assert_eq!(
        allocations(),
        after_first,
        "eval allocated after the first call"
    );
    assert_eq!(first, model.eval(&inputs[0], &mut scratch));
}
