//! The table's geometry (ITTF dimensions, as in parameters.md), in the paper's world frame.

use nalgebra::Vector3;

/// Table length along x, m (our end at x = 0, the opponent's at x = 2.74).
pub const LENGTH: f64 = 2.74;
/// Table width along y, m (from y = 0 to y = 1.525).
pub const WIDTH: f64 = 1.525;
/// Height of the table top, m (the world frame's z = 0).
pub const TOP_Z: f64 = 0.0;
/// Height of the floor, m: the table top is 0.76 m above it (ITTF Handbook, rule 2.1.3).
pub const FLOOR_Z: f64 = -0.76;
/// x of the net plane, m (half the length).
pub const NET_X: f64 = 1.37;
/// Net height above the table top, m.
pub const NET_HEIGHT: f64 = 0.1525;
/// How far the net reaches beyond each side of the table, m (ITTF rule 2.2.2).
pub const NET_OVERHANG: f64 = 0.1525;

/// Whether a point's (x, y) lies over the table top (edges included).
pub fn over_table(p: &Vector3<f64>) -> bool {
    (0.0..=LENGTH).contains(&p.x) && (0.0..=WIDTH).contains(&p.y)
}

/// Whether a point's (x, y) lies over the opponent's half (x > the net).
pub fn over_opponent_court(p: &Vector3<f64>) -> bool {
    over_table(p) && p.x > NET_X
}

/// Whether a point's (x, y) lies over our half (x < the net).
pub fn over_our_court(p: &Vector3<f64>) -> bool {
    over_table(p) && p.x < NET_X
}

/// Whether y lies within the net's extent (the table width plus the overhang each side).
pub fn within_net_span(y: f64) -> bool {
    (-NET_OVERHANG..=WIDTH + NET_OVERHANG).contains(&y)
}
