//! One code path for the serial and the parallel evaluation.
//!
//! Each output slot is computed from its own inputs alone, so how rayon splits the work
//! cannot change any slot. Every sum over slots (forces on a body, `W`, the maxima) is
//! taken afterwards, serially and in slot order. The parallel path therefore gives the
//! serial path's numbers bit for bit, not merely up to floating-point reassociation.

/// Below this many slots per task, rayon's scheduling costs more than the work.
#[cfg(feature = "parallel")]
const MIN_SLOTS_PER_TASK: usize = 256;

/// Sets `outputs[i] = slot(i)` for every `i`, on rayon's pool when `parallel` is set and
/// the `parallel` feature is on.
pub(crate) fn fill<T: Send>(parallel: bool, outputs: &mut [T], slot: impl Fn(usize) -> T + Sync) {
    #[cfg(feature = "parallel")]
    if parallel {
        use rayon::prelude::*;
        outputs
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_SLOTS_PER_TASK)
            .for_each(|(i, output)| *output = slot(i));
        return;
    }
    let _ = parallel;
    for (i, output) in outputs.iter_mut().enumerate() {
        *output = slot(i);
    }
}

/// Calls `slot(i, &mut slots[i])` for every `i`, on rayon's pool when `parallel` is set and
/// the `parallel` feature is on. A slot may carry state from one step to the next.
pub(crate) fn update<T: Send>(
    parallel: bool,
    slots: &mut [T],
    slot: impl Fn(usize, &mut T) + Sync,
) {
    #[cfg(feature = "parallel")]
    if parallel {
        use rayon::prelude::*;
        slots
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_SLOTS_PER_TASK)
            .for_each(|(i, s)| slot(i, s));
        return;
    }
    let _ = parallel;
    for (i, s) in slots.iter_mut().enumerate() {
        slot(i, s);
    }
}
