//! Pictures of robot bodies: every module drawn as its boxes in 3-D on a ground grid, as PNG or SVG.
//!
//! A small software renderer (no GPU, no window system): the body's boxes in their start pose
//! ([`scene`]), projected by an isometric or perspective [`camera`], their visible faces shaded and drawn
//! far to near (painter's order, [`draw`]). Each module kind has its colour; a joint's hinge axis is drawn
//! through it. The ground under the robot is its environment's ([`floor`]): a grid on flat ground, the
//! same grid turned with the robot on a slope, terraces for steps, a shaded relief for rough ground.

pub mod camera;
pub mod draw;
pub mod floor;
pub mod scene;
pub mod source;

pub use camera::{Camera, Projection, View};
pub use draw::{
    Ground, Image, Overlay, Picture, Render, RenderError, paint_with, picture, picture_with, svg,
    view, write_picture,
};
pub use scene::{Part, Scene};
