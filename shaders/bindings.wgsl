// Resource bindings of the trace entry point: declared from the table in src/gpu/bindings.rs,
// which also makes the host's bind groups; only the kinds the scene contains are declared.
//#insert bindings
//#if BAKED
// The materials, lights and primitives are constants of the generated code instead.
//#else

fn material_at(i: u32) -> Material {
    return materials[i];
}

//#if LIGHTS
fn light_at(i: u32) -> Light {
    return lights[i];
}
//#endif
//#endif
