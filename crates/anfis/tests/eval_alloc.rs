//! `Anfis::eval` must not allocate: counted with a wrapping global allocator
//! (per thread, so the test harness's own threads do not interfere).

use railcosim_test_support::alloc::{allocations, CountingAlloc};

use railcosim_anfis::benchmarks::reference_model_27;
use railcosim_anfis::EvalScratch;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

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
