//! Row-parallel loops: with rayon behind the default `parallel` feature, serial without it
//! (so the crate builds for wasm32).

/// Calls `f(state, row_index, row)` for every `row_len`-long row of `data`, with one `state`
/// from `init` per worker thread.
pub(crate) fn for_each_row<T, S, I, F>(data: &mut [T], row_len: usize, init: I, f: F)
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, usize, &mut [T]) + Sync + Send,
{
    if row_len == 0 {
        return;
    }
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        data.par_chunks_mut(row_len)
            .enumerate()
            .for_each_init(init, |state, (r, row)| f(state, r, row));
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut state = init();
        for (r, row) in data.chunks_mut(row_len).enumerate() {
            f(&mut state, r, row);
        }
    }
}

/// `(0..n).map(f).collect()`, in parallel where available.
pub(crate) fn map_range<T, F>(n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        (0..n).map(f).collect()
    }
}
