//! What a rendered image records of where it came from.

/// What the image records of where it came from ([`Save::provenance`]): the program, the
/// backend, the adapter and driver (a GPU render), the scene's name and hash, the settings.
pub(super) fn provenance(
    spec: &str,
    scene: &whitted::Scene,
    backend: &whitted::Backend,
    stats: &whitted::RenderStats,
    shader: whitted::gpu::ShaderChoice,
) -> Vec<(String, String)> {
    let r = &scene.render;
    let mut out = vec![(
        "Software".to_string(),
        format!("whitted {}", env!("CARGO_PKG_VERSION")),
    )];
    let gpu = backend.describe();
    match gpu.strip_prefix("gpu [").and_then(|g| g.strip_suffix(']')) {
        Some(adapter) => out.extend([
            ("whittedBackend".to_string(), "gpu".to_string()),
            ("whittedAdapter".to_string(), adapter.to_string()),
        ]),
        None => out.push(("whittedBackend".to_string(), gpu)),
    }
    out.extend([
        ("whittedScene".to_string(), spec.to_string()),
        (
            "whittedSceneHash".to_string(),
            format!("{:016x}", whitted::render_id(scene, "")),
        ),
        (
            "whittedSettings".to_string(),
            format!(
                "{}x{} {} depth {} min_weight {} traversal {} shader {shader:?}",
                r.width,
                r.height,
                r.sampling(),
                r.max_depth,
                r.min_weight,
                stats.traversal.name()
            ),
        ),
    ]);
    out
}
