//! The integration tests, in one binary (as wgpu keeps its own, tests/tests/root.rs): each file
//! of tests/ is a module of it, so `cargo test --release NAME` finds a test by its name as
//! before and `cargo test --release --test main -- parity::` runs one file's tests. One
//! binary links wgpu once instead of once a file.

mod common;

mod adaptive;
mod bad_input;
mod bench;
mod bvh;
mod camera_paths;
mod check;
mod checker;
mod cli;
mod compare_images;
mod cpu_reference;
mod differential;
mod docs;
mod f32_limits;
mod files;
mod gpu_properties;
mod hard_geometry;
mod hard_numerics;
mod hardware;
mod house;
mod instances;
mod interrupts;
mod layout;
mod library_api;
mod loop_budget;
mod many_images;
mod memory;
mod mesh_loading;
mod parity;
mod png_encoding;
mod progress;
mod properties;
mod provenance;
mod ray_tree;
mod scene_loading;
mod shader_structure;
mod smooth;
mod start_up;
mod tie_properties;
mod ties;
