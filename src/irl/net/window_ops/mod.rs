//! The windowed per-state CNN's steps ([`super::window`]) as candle custom ops with their own
//! backward, each one pass over the windows each way: [`WindowConv`], a strided 3x3 conv inside
//! each window (im2col and matrix product a few windows at a time); [`WindowMoments`], batch
//! norm's mean and variance over every state and position from the background and the windows;
//! [`WindowTail`], a window's change of `relu(bn(x))`; [`WindowTailConv`], the tail and the next
//! layer's conv together, so the tails are never held whole; [`WindowFc`], FC1 of the windows,
//! each read against the slice of FC1's weight at its place on the map.
//!
//! Windows are kept position-major, `[states * k * k, channels]`, and the background map
//! `[h * w, channels]`, so a row of a window and the stretch of map under it are one contiguous
//! run of memory. Built from candle ops, the same steps gathered through index lists, expanded
//! every window to the full map at FC1 and allocated a zero gradient per operand: most of a
//! parking step was memory traffic, not arithmetic.

mod conv;
mod fc;
mod moments;
mod plan;
mod tail;
mod tail_conv;
#[cfg(test)]
mod tests;

pub use conv::WindowConv;
pub use fc::WindowFc;
pub use moments::WindowMoments;
pub use plan::Windows;
pub use tail::WindowTail;
pub use tail_conv::WindowTailConv;

/// The channel count the kernels unroll their channel loops for, known to the compiler: the
/// nets' default ([`super::NetShape`]'s). Other counts take the same loops read at run time.
const UNROLLED: usize = super::DEFAULT_CHANNELS;
