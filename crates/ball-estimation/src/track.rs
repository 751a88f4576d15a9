//! Measurements, their validation, and the set of rejected indices.

use nalgebra::Vector3;

use crate::error::Error;

/// Largest track accepted: 1024 measurements (a one-second flight at 1 kHz). The fit's
/// memory is fixed; the cap bounds the work of one call.
pub const MAX_TRACK_LEN: usize = 1024;

/// One timestamped position of the ball's centre, in the track's frame (z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time stamp, s (any origin; strictly increasing along a track).
    pub t: f64,
    /// Measured centre position, m.
    pub position: Vector3<f64>,
}

impl Observation {
    /// An observation from its parts.
    pub fn new(t: f64, position: Vector3<f64>) -> Self {
        Self { t, position }
    }
}

/// Checks a track: not empty, at most [`MAX_TRACK_LEN`], finite, strictly increasing times.
pub fn validate_track(track: &[Observation]) -> Result<(), Error> {
    if track.is_empty() {
        return Err(Error::EmptyTrack);
    }
    if track.len() > MAX_TRACK_LEN {
        return Err(Error::TooLong {
            len: track.len(),
            max: MAX_TRACK_LEN,
        });
    }
    for (i, o) in track.iter().enumerate() {
        if !o.t.is_finite() {
            return Err(Error::NonFinite {
                quantity: "time",
                index: i,
                value: o.t,
            });
        }
        if let Some(&value) = o.position.iter().find(|c| !c.is_finite()) {
            return Err(Error::NonFinite {
                quantity: "position",
                index: i,
                value,
            });
        }
        if i > 0 {
            let prev = track[i - 1].t;
            if o.t == prev {
                return Err(Error::Duplicate {
                    index: i,
                    time: o.t,
                });
            }
            if o.t < prev {
                return Err(Error::Unsorted {
                    index: i,
                    time: o.t,
                    previous: prev,
                });
            }
        }
    }
    Ok(())
}

/// A set of measurement indices below [`MAX_TRACK_LEN`] (a fixed-size bit set): the
/// measurements a fit rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IndexSet {
    bits: [u64; MAX_TRACK_LEN / 64],
}

impl IndexSet {
    /// The empty set.
    pub const fn new() -> Self {
        Self {
            bits: [0; MAX_TRACK_LEN / 64],
        }
    }

    /// Adds `i` (< [`MAX_TRACK_LEN`]; larger indices are ignored).
    pub fn insert(&mut self, i: usize) {
        if i < MAX_TRACK_LEN {
            self.bits[i / 64] |= 1 << (i % 64);
        }
    }

    /// Whether `i` is in the set.
    pub fn contains(&self, i: usize) -> bool {
        i < MAX_TRACK_LEN && self.bits[i / 64] & (1 << (i % 64)) != 0
    }

    /// Number of indices.
    pub fn len(&self) -> usize {
        self.bits.iter().map(|b| b.count_ones() as usize).sum()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The indices in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        (0..MAX_TRACK_LEN).filter(|&i| self.contains(i))
    }
}
