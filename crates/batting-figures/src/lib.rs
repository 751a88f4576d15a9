//! SVG figures of a planned and simulated stroke: the content of the seed paper's
//! Figures 3-6, drawn from our own runs with `plotters`' SVG backend (text is written as
//! `<text>` elements, so no font library is needed).
//!
//! For one scenario:
//! - (a) the paths of ball and paddle: the ball in the closed-loop simulation (solid), the
//!   commanded paddle centre (dashed), the paddle's start p_P^0 (circle) and the target
//!   p_B^d (cross), with the table and the net; a 3D projection, the top view (x, y) and the
//!   side view (x, z). The paper's Figures 3(a)-6(a).
//! - (b) the ball's x, y, z against time when the post-impact velocity comes from Liu et al.
//!   (2012)'s closed form of the simplified model (6) (method `"liu"`, solid) and from the
//!   full model, eq. (8) (method `"full"`, dashed), both simulated closed loop. Figures 4(b)-6(b).
//! - (c) the commanded |v_P| and |ω_P| against time, and J_Euler(t) − J_opt(t), the gap in
//!   the cumulative acceleration functional of eq. (12) between the Euler-angle baseline of
//!   Sec. 6.3 and the optimal arc, with the impact time t_i starred. Figures 3(b)-6(c).
//!
//! And for a batch of strokes, [`batch_landing_plot`]: a top view of the table with where
//! each ball was struck and where it landed, coloured by outcome.
//!
//! The data of each panel ([`StrokeRun::ball_samples`], [`StrokeRun::paddle_samples`],
//! [`paddle_history`]) is computed apart from the drawing, so that it can be checked.
//! Figures allocate freely: they are outside the planning path.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod data;
mod error;
mod panels;
mod toolkit;

pub use data::{
    BallTrace, BatchPoint, MAX_SAMPLES, MIN_SAMPLES, MISS_TAIL, PaddleHistory, SAMPLE_STEP,
    StrokeRun, paddle_history,
};
pub use error::FigureError;
pub use panels::{
    FigureSpec, MAX_OUTCOMES, ball_xyz_figure, batch_landing_plot, paddle_figure, paths_figure,
    write_figures,
};
