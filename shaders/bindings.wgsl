// Resource bindings of the trace entry point; only the kinds the scene contains are declared.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
//#if LIGHTS
@group(0) @binding(2) var<storage, read> lights: array<Light>;
//#endif
//#if SPHERES
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
//#endif
//#if PLANES
@group(0) @binding(4) var<storage, read> planes: array<Plane>;
//#endif
//#if TRIANGLES
@group(0) @binding(5) var<storage, read> triangles: array<Triangle>;
//#endif
// One entry per pixel of the tile.
@group(0) @binding(6) var<storage, read_write> output: array<PixelOut>;
