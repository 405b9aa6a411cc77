//! `eval`, `eval_lights`, `eval_batch` and `eval_lights_batch` do not
//! allocate: a counting global allocator sees no allocation on the
//! evaluating thread, for one leaf and for many, every instruction set,
//! both `tanh`s and both arithmetics. (A rejected call allocates its error
//! message, and only then.)

mod common;

use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::cell::Cell;

use common::{Gen, random_rrf};
use rrf_core::glam::Vec3;
use rrf_core::{Arithmetic, EvalOptions, Isa, Layout, PointLight, Rrf, Tanh};

/// The system allocator, counting the allocations of each thread.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the
// counter is a thread-local `Cell` with a const initialiser, which neither
// allocates nor runs a destructor.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: AllocLayout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: AllocLayout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: AllocLayout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: AllocLayout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// Raw input columns of `n` samples around the models' training box.
fn columns(g: &mut Gen, layout: Layout, n: usize) -> Vec<Vec<f32>> {
    (0..layout.dim()).map(|_| (0..n).map(|_| g.range(-1.5, 1.5)).collect()).collect()
}

#[test]
fn evaluation_does_not_allocate() {
    let n_p = 3;
    let layout = Layout::new(n_p).unwrap();
    let mut g = Gen::new(17);
    // 3000 samples: full 1024-sample chunks and a partial one, full blocks
    // of 16 and a partial one.
    let cols = columns(&mut g, layout, 3000);
    let refs: Vec<&[f32]> = cols.iter().map(Vec::as_slice).collect();
    let mut light_refs = refs.clone();
    light_refs[Layout::LIGHT..Layout::LIGHT + 3].fill(&[]);
    let lights: Vec<PointLight> = (0..4)
        .map(|k| PointLight { position: Vec3::new(0.3 * k as f32, 0.5, -0.2), intensity: Vec3::splat(1.0 + k as f32) })
        .collect();
    let mut out = vec![Vec3::ZERO; 3000];
    // One leaf, and a tree of many (the grouping by leaf of eval_batch).
    let models: Vec<Rrf> = vec![random_rrf(3, n_p, 0), random_rrf(4, n_p, 6)];
    assert_eq!(models[0].tree().leaf_count(), 1);
    assert!(models[1].tree().leaf_count() > 8, "{}", models[1].tree().leaf_count());
    let a = [0.2, 0.4, 0.6];
    let (x_p, v, l, n) = (Vec3::new(0.1, -0.9, 0.3), Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.0, 0.9, 0.0), Vec3::Y);
    let mut checked = 0;
    for model in &models {
        for isa in Isa::available() {
            for tanh in [Tanh::Fast, Tanh::Exact] {
                for arithmetic in [Arithmetic::Fused, Arithmetic::Separate] {
                    let rrf = model.clone().with_options(EvalOptions { tanh, arithmetic, isa });
                    let mut sink = Vec3::ZERO;
                    let count = allocations(|| {
                        sink += rrf.eval(x_p, v, l, n, &a);
                        sink += rrf.eval(x_p, v, l, n, &[]); // missing parameters read as 0
                        sink += rrf.eval_lights(x_p, v, n, &a, &lights);
                        rrf.eval_batch(&refs, &mut out).unwrap();
                        sink += out[2999];
                        rrf.eval_lights_batch(&light_refs, &lights, &mut out).unwrap();
                        sink += out[0];
                    });
                    assert_eq!(count, 0, "{isa:?} {tanh:?} {arithmetic:?}: {count} allocations");
                    assert!(sink.is_finite());
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 8);
    // Messages are built on failure only.
    let rrf = &models[1];
    assert!(allocations(|| assert!(rrf.eval_batch(&refs[..refs.len() - 1], &mut out).is_err())) >= 1);
    // The counter does see allocations (the test can fail).
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}
