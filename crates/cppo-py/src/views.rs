//! NumPy arrays that view a batch's Rust buffers without copying (`BatchedEnv`, `StockBatch`).
//!
//! Safety of a view: the buffers are allocated once when the batch is built and never resized,
//! so the memory stays where it is for as long as `owner` (which holds it, and is stored as
//! the array's base object) is alive.

use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// A `[rows, cols]` array viewing `data`, kept alive by `owner`.
pub fn view2<'py, T: numpy::Element, O>(
    owner: &Bound<'py, O>,
    data: &[T],
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray2<T>> {
    let view = ArrayView2::from_shape((rows, cols), data).expect("buffer sizes match");
    // SAFETY: see the module docs; `owner` is the array's base object.
    unsafe { PyArray2::borrow_from_array(&view, owner.clone().into_any()) }
}

/// A `[len]` array viewing `data`, kept alive by `owner`.
pub fn view1<'py, T: numpy::Element, O>(
    owner: &Bound<'py, O>,
    data: &[T],
) -> Bound<'py, PyArray1<T>> {
    let view = ArrayView1::from(data);
    // SAFETY: as for `view2`.
    unsafe { PyArray1::borrow_from_array(&view, owner.clone().into_any()) }
}
