//! Pictures of throws drawn with egui: the 3D scene ([`scene`], through a [`camera::Camera`]).

pub mod camera;
pub mod scene;
