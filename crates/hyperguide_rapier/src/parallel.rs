//! One code path for the serial and the parallel evaluation.
//!
//! Each output slot is computed from its own inputs alone, so how rayon splits the work
//! cannot change any slot. Every sum across slots is taken in a fixed order: a body adds
//! up its pairs' pushes in list order, and `W` and the maxima are summed serially. The
//! parallel path therefore gives the serial path's numbers bit for bit, not merely up to
//! floating-point reassociation.

/// Below this many slots per task, rayon's scheduling costs more than the work.
#[cfg(feature = "parallel")]
const MIN_SLOTS_PER_TASK: usize = 256;

/// Fewer slots than this run serially even when `parallel` is set: waking rayon's workers
/// costs more than it saves (measured at N = 1,000 bodies on 2 cores, see BENCHMARKS.md).
#[cfg(feature = "parallel")]
const MIN_SLOTS_IN_PARALLEL: usize = 4096;

/// Sets `outputs[i] = slot(i)` for every `i`, as [`for_each_slot`] does.
pub(crate) fn fill<T: Send>(parallel: bool, outputs: &mut [T], slot: impl Fn(usize) -> T + Sync) {
    for_each_slot(parallel, outputs, |i, output| *output = slot(i));
}

/// Calls `slot(i, &mut slots[i])` for every `i`, on rayon's pool when `parallel` is set,
/// the `parallel` feature is on and there are enough slots. A slot may carry state from one
/// step to the next.
pub(crate) fn for_each_slot<T: Send>(
    parallel: bool,
    slots: &mut [T],
    slot: impl Fn(usize, &mut T) + Sync,
) {
    for_each_chunk(parallel, slots, 1, slot);
}

/// [`for_each_slot`] for slots that each stand for `per_slot` items: as parallel as that many
/// items would be.
pub(crate) fn for_each_chunk<T: Send>(
    parallel: bool,
    slots: &mut [T],
    per_slot: usize,
    slot: impl Fn(usize, &mut T) + Sync,
) {
    #[cfg(feature = "parallel")]
    if parallel && slots.len() * per_slot >= MIN_SLOTS_IN_PARALLEL {
        use rayon::prelude::*;
        slots
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_SLOTS_PER_TASK.div_ceil(per_slot))
            .for_each(|(i, s)| slot(i, s));
        return;
    }
    let _ = (parallel, per_slot);
    for (i, s) in slots.iter_mut().enumerate() {
        slot(i, s);
    }
}

/// [`for_each_slot`] over two slices of the same length side by side: `slot(i, &mut
/// firsts[i], &mut seconds[i])` for every `i`.
pub(crate) fn for_each_zipped<A: Send, B: Send>(
    parallel: bool,
    firsts: &mut [A],
    seconds: &mut [B],
    slot: impl Fn(usize, &mut A, &mut B) + Sync,
) {
    debug_assert_eq!(firsts.len(), seconds.len(), "zipped slots differ in length");
    #[cfg(feature = "parallel")]
    if parallel && firsts.len() >= MIN_SLOTS_IN_PARALLEL {
        use rayon::prelude::*;
        firsts
            .par_iter_mut()
            .zip(seconds.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_SLOTS_PER_TASK)
            .for_each(|(i, (a, b))| slot(i, a, b));
        return;
    }
    let _ = parallel;
    for (i, (a, b)) in firsts.iter_mut().zip(seconds.iter_mut()).enumerate() {
        slot(i, a, b);
    }
}
