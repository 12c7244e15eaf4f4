//! Neighbour search: which pairs of bubbles (and which periodic images) can touch.
//!
//! (stub: to be written)

use crate::math::IVec2;

/// A pair that may interact: bubble `i` and the image `shift` of bubble `j`, `i < j`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CandidatePair {
    pub i: u32,
    pub j: u32,
    pub shift: IVec2,
}
