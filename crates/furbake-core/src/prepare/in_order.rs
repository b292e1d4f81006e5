//! Per-item work in parallel, consumed in item order: the pattern of every per-triangle pass
//! whose results are summed (a float sum in any other order would change the bytes).
//!
//! Items go in blocks: each block is mapped in parallel into one buffer, reused, and then
//! visited in order, so a pass over millions of triangles allocates one block's results, not
//! all of them (a fresh allocation that size costs its page faults again on every pass).

use rayon::prelude::*;

/// Items per block: few blocks (each is a wait for every thread, long on a busy machine), each
/// a buffer of a few MiB.
const BLOCK: usize = 1 << 18;

/// `visit(map(item))` for every `stride`-long item of `items` (the last, shorter one dropped,
/// as `chunks_exact` does), `map` in parallel, `visit` in item order.
pub fn for_each<T: Sync, R: Send>(
    items: &[T],
    stride: usize,
    map: impl Fn(&[T]) -> R + Sync,
    mut visit: impl FnMut(R),
) {
    let mut results: Vec<R> = Vec::with_capacity(BLOCK);
    let whole = items.len() / stride * stride;
    for block in items[..whole].chunks(BLOCK * stride) {
        block
            .par_chunks_exact(stride)
            .map(&map)
            .collect_into_vec(&mut results);
        results.drain(..).for_each(&mut visit);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn visits_every_item_once_in_order() {
        let items: Vec<u32> = (0..3 * super::BLOCK as u32 + 7).collect();
        let mut seen = Vec::new();
        super::for_each(&items, 3, |t| t[0] + t[1] + t[2], |s| seen.push(s));
        let expected: Vec<u32> = items.chunks_exact(3).map(|t| t.iter().sum()).collect();
        assert_eq!(seen, expected);
    }
}
