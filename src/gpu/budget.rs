//! The loop budget of the trace shader: why a render can never lose a ray to a driver's loop
//! limiter, and the numbers the host composes into the shader to make it so.
//!
//! llvmpipe (Mesa's CPU driver, behind lavapipe) runs `lanes` invocations as one SIMD vector
//! and keeps one counter per vector for all its loops together: every pass through the end of
//! any loop body counts one, whichever lanes are active, and once 65535 have counted every
//! loop exits at once (LP_MAX_TGSI_LOOP_ITERATIONS). Rays are then silently dropped. A vector
//! loop runs while any lane is active, so with divergent lanes its count is not any lane's.
//!
//! The rule: each lane keeps what it has spent (`charged`), and before every iteration of every
//! loop it pays the iteration's weight, 1 + the number of loop statements inside the body (at
//! any depth, through calls); a loop whose trip count has a static bound (the sample position's
//! cycle walks, a BVH leaf) may instead be paid for in advance by that bound. A lane that
//! cannot pay stops, saves its state and is resumed by the next dispatch.
//!
//! Why the vector then stays under `lanes * budget + slack` counts:
//! - One entry into a loop costs the vector t + 1 counts, t the most iterations any lane runs
//!   in it (masked execution: the vector passes through the body once more when the last lanes
//!   leave, and once when none enters).
//! - Each of the t iterations is run by some lane, which paid 1 for it.
//! - The + 1 of a loop L nested in a loop P happens once per iteration of P, and is paid by a
//!   lane running that iteration of P (its weight counts L); if no lane runs it, that pass of P
//!   is itself the + 1 of P, paid further out, which counted L too (at any depth).
//! - What is left are the loops of the entry point outside every paid loop, and the last,
//!   masked pass of the step loop itself with one pass of each loop inside it: their counts
//!   are bounded by the stack sizes and STEP_WEIGHT ([`slack`]).
//!
//! So a per-lane budget of (cap / 2 - slack) / lanes keeps a vector at half the cap. The counts
//! are those of the loop statements of the WGSL source, which tests/shader_structure.rs reads
//! from naga's IR for every shader variant and compares with [`weights`].

use super::key::ShaderKey;
use super::primitive::Primitive;

/// Loop statements in one query (closest hit or shadow): a flat loop per primitive kind that
/// has one ([`ShaderKey::flat_loop`]), and for a BVH its node loop and leaf loop. A baked
/// shader has none.
pub fn query_loops(key: &ShaderKey) -> u32 {
    if key.baked.is_some() {
        return 0;
    }
    Primitive::ALL.iter().filter(|&&k| key.flat_loop(k)).count() as u32
        + if key.ray_query {
            // The candidate loop.
            1
        } else if key.bvh.is_some() {
            2
        } else {
            0
        }
}

/// The weights the shader pays: (STEP_WEIGHT, LIGHT_WEIGHT), for an iteration of the step loop
/// and of the light loop.
pub fn weights(key: &ShaderKey) -> (u32, u32) {
    let q = query_loops(key);
    // The two cycle walks of the sample position (none where the points are given: an
    // adaptive render's POINTS variant).
    let walks = if key.points { 0 } else { 2 };
    if key.one_query {
        // The light loop opens the next light's shadow query; the step loop runs it. The
        // step's body: the cycle walks, the one query (closest hit or shadow) and the light
        // loop.
        return (1 + walks + q + key.lights as u32, 1);
    }
    let light = 1 + q;
    // The step's body: the cycle walks, the closest-hit query, and the light loop with the
    // shadow query inside it.
    let step = 1 + walks + q + if key.lights { 1 + q } else { 0 };
    (step, light)
}

/// BVH_STACK as composed: the tree's traversal stack, or 1 (an unused array) without a tree.
pub fn bvh_stack(key: &ShaderKey) -> u32 {
    match key.bvh {
        Some(depth) if key.baked.is_none() => depth,
        _ => 1,
    }
}

/// Vector counts from loops no lane pays for: the two loops of the sample grid (at most three
/// passes each), the step loop's last pass (when the last lanes leave, the vector still runs
/// its body masked, and with it one pass of every loop inside: STEP_WEIGHT), and room for
/// the copies that save and load the state's two stacks (resume.wgsl copies the state whole;
/// a driver may make a loop of each array's copy, at most its size + 1).
pub fn slack(key: &ShaderKey) -> u32 {
    let stacks = (key.stack_size + 1) + (bvh_stack(key) + 1);
    2 * 3 + weights(key).0 + 2 * stacks
}

/// The budget of one invocation on an adapter whose loop limiter ends a vector of `lanes`
/// invocations after `cap` counts: the vector stays at half the cap at most.
pub fn lane_budget(key: &ShaderKey, cap: u32, lanes: u32) -> u32 {
    (cap / 2).saturating_sub(slack(key)) / lanes.max(1)
}

/// The budget of one invocation on an adapter without a loop limiter: large, so that a
/// dispatch is cut only by its tile, yet bounded so that no invocation runs for seconds.
pub const UNCAPPED_BUDGET: u32 = 1 << 24;

/// The first Mesa major version whose llvmpipe was measured without a loop cap
/// (examples/loop_cap_probe.rs: 25.0.7 runs loops of 10^6 iterations to their end).
pub const UNCAPPED_MESA: u32 = 25;

/// The loop cap of an adapter of this name, driver and driver info: llvmpipe's 65535 before
/// Mesa [`UNCAPPED_MESA`], else none ([`super::GpuRenderer::loop_cap`]).
pub fn llvmpipe_loop_cap(name: &str, driver: &str, driver_info: &str) -> Option<u32> {
    let llvmpipe = [name, driver]
        .iter()
        .any(|s| s.to_lowercase().contains("llvmpipe"));
    // "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)": the major version after "Mesa ".
    let major = driver_info
        .split("Mesa ")
        .nth(1)
        .and_then(|v| v.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|m| m.parse::<u32>().ok());
    // Measured capped on 22.3 and uncapped on 25.0; the versions between are taken as capped,
    // and so is an llvmpipe whose version cannot be read.
    (llvmpipe && major.is_none_or(|m| m < UNCAPPED_MESA)).then_some(super::LLVMPIPE_LOOP_CAP)
}

/// SIMD lanes of a llvmpipe vector, from the adapter's name (`llvmpipe (LLVM 15.0.6, 256
/// bits)`: 256 / 32 = 8); 16 (512 bits, the widest llvmpipe builds) if the name does not say.
pub fn llvmpipe_lanes(adapter_name: &str) -> u32 {
    adapter_name
        .split(|c: char| !c.is_ascii_alphanumeric())
        .collect::<Vec<_>>()
        .windows(2)
        .find(|w| w[1] == "bits")
        .and_then(|w| w[0].parse::<u32>().ok())
        .filter(|&bits| bits >= 32)
        .map_or(16, |bits| bits / 32)
}

/// What permute_bound of rng.wgsl returns: the most iterations of a cycle walk over `l`.
fn permute_bound(l: u32) -> u32 {
    let l = l.max(1);
    l.next_power_of_two() + 1 - l
}

/// The least budget with which every state of an invocation gets one step further: a step,
/// and the dearest thing a step pays for (a sample position, a light with a BVH leaf).
pub fn min_budget(key: &ShaderKey, samples: u32) -> u32 {
    let (step, light) = weights(key);
    let (m, k) = crate::sample::grid(samples);
    let sample = 1 + permute_bound(m) + permute_bound(k);
    let leaf = 2 + crate::bvh::MAX_LEAF as u32;
    step + sample.max(light + leaf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_walks_stay_within_their_bound() {
        // The walk of sample.rs's permute, counted, for every length the sample grid uses
        // (at most 64 columns or rows at 4096 samples) and many permutations.
        for l in 1..=64u32 {
            for p in (0..2000u32).map(|i| i.wrapping_mul(0x9e37_79b9)) {
                for i in 0..l {
                    let walk = crate::sample::permute_walk(i, l, p);
                    assert!(walk <= permute_bound(l), "l {l} p {p} i {i}: {walk}");
                }
            }
        }
    }

    #[test]
    fn the_loop_cap_follows_the_mesa_version() {
        let name = "llvmpipe (LLVM 15.0.6, 256 bits)";
        let cap = |info| llvmpipe_loop_cap(name, "llvmpipe", info);
        assert_eq!(cap("Mesa 22.3.6 (LLVM 15.0.6)"), Some(65535));
        assert_eq!(cap("Mesa 24.2.8-1 (LLVM 17.0.6)"), Some(65535));
        assert_eq!(cap("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"), None);
        assert_eq!(cap("Mesa 26.1.0 (LLVM 19.1.7)"), None);
        assert_eq!(cap("something else"), Some(65535));
        assert_eq!(llvmpipe_loop_cap("NVIDIA H100", "NVIDIA", "575.57"), None);
    }

    #[test]
    fn lanes_come_from_the_adapter_name() {
        assert_eq!(llvmpipe_lanes("llvmpipe (LLVM 15.0.6, 256 bits)"), 8);
        assert_eq!(llvmpipe_lanes("llvmpipe (LLVM 17.0.6, 128 bits)"), 4);
        assert_eq!(llvmpipe_lanes("llvmpipe (LLVM 19.1.0, 512 bits)"), 16);
        assert_eq!(llvmpipe_lanes("llvmpipe"), 16);
        assert_eq!(llvmpipe_lanes("llvmpipe (0 bits)"), 16);
    }

    #[test]
    fn the_budget_leaves_room_for_real_work() {
        // The last key of the tests' walk over every variant (tests/common/keys.rs): the
        // hardware traversal with planes, every material feature, the naive numerics,
        // resumable and restarting, adaptive points.
        let key = ShaderKey {
            kinds: crate::gpu::key::Kinds::default()
                .with(crate::gpu::primitive::Primitive::Plane, true),
            smooth: false,
            instances: false,
            lights: true,
            secondary: true,
            refractive: true,
            fresnel: true,
            checker: true,
            stack_size: 65,
            naive_sphere: true,
            fixed_offset: Some(1e-4f32.to_bits()),
            baked: None,
            bvh: None,
            tree_only: true,
            resumable: true,
            restart: true,
            one_query: false,
            ray_query: true,
            points: true,
        };
        for lanes in [1, 4, 8, 16] {
            let b = lane_budget(&key, 65535, lanes);
            assert!(b as u64 * lanes as u64 + slack(&key) as u64 <= 65535 / 2);
            assert!(b > 1000, "{b}");
        }
    }
}
