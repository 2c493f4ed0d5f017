//! Fuzz target: any bytes, read as a scene file, must give a scene or an error, never a panic;
//! a scene that loads must validate and, shrunk to a few pixels, render on the CPU without NaN.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(mut scene) = whitted::Scene::from_toml_str(text, "fuzz.toml") {
        assert!(scene.validate().is_ok());
        // Keep each render tiny: the fuzzer is after the loader, not after slow scenes.
        scene.render.width = 2;
        scene.render.height = 2;
        scene.render.samples = scene.render.samples.min(2);
        scene.render.max_depth = scene.render.max_depth.min(3);
        if scene.objects.len() <= 64 {
            let img = whitted::cpu::render(&scene).expect("a loaded scene renders").image;
            let nan = img.pixels.iter().flatten().any(|v| v.is_nan());
            assert!(!nan, "NaN in a render of:\n{text}");
        }
    }
});
