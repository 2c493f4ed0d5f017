//! A bounding volume hierarchy over a scene's finite primitives (spheres and triangles; infinite
//! planes stay outside), built once per scene on the host with binned SAH and flattened into one
//! array that the CPU reference (in f64) and the WGSL shader (in f32) both traverse, so that a
//! ray costs about O(log n) instead of O(n).
//!
//! Layout: node `i` holds its bounds and either two children (`count == 0`, children at
//! `first` and `first + 1`) or a leaf's `count` entries of `refs` from `first`. Children are
//! stored side by side so that one index names both.

use glam::DVec3;

pub use crate::scene::aabb::Aabb;
use crate::scene::{Object, Shape};

/// Scenes with more finite primitives than this get a BVH (fewer are faster as a flat loop,
/// and are baked into the shader by default).
pub const MIN_PRIMITIVES: usize = 64;

/// The one rule both backends follow: whether `objects` get a BVH (more than
/// [`MIN_PRIMITIVES`] finite ones: spheres and triangles; planes stay in a flat loop).
pub fn wanted(objects: &[Object]) -> bool {
    objects.iter().filter(|o| o.shape.is_bounded()).count() > MIN_PRIMITIVES
}

/// The bit that marks an entry of a scene's top-level tree as an instance (its index in
/// `Scene::instances` below it), not an object.
pub const INSTANCE: u32 = 1 << 31;

/// Whether a scene gets a tree: [`wanted`] for its objects, or instances (always in one).
pub fn scene_wanted(scene: &crate::Scene) -> bool {
    wanted(&scene.objects) || !scene.instances.is_empty()
}

/// The tree both backends traverse first: over the scene's finite objects and its
/// instances (each entry [`INSTANCE`] | its index, its box around its placed mesh).
pub fn top_level(scene: &crate::Scene) -> Bvh {
    let mesh_bounds: Vec<Aabb> = scene.meshes.iter().map(|m| m.bounds()).collect();
    let objects = scene.objects.iter().enumerate();
    let objects = objects.filter_map(|(i, o)| Some((i as u32, o.shape.bounds()?)));
    let instances = scene.instances.iter().enumerate().map(|(k, i)| {
        let b = mesh_bounds
            .get(i.mesh.0)
            .map_or(Aabb::EMPTY, |b| i.bounds(b));
        (INSTANCE | k as u32, b)
    });
    Bvh::over(objects.chain(instances).collect())
}

/// The tree over a mesh's triangles in its own space (entries: the triangles' indices), which
/// both backends traverse with a ray moved into that space.
pub fn mesh_tree(mesh: &crate::MeshDef) -> Bvh {
    let boxes = mesh.triangles.iter().enumerate().map(|(j, t)| {
        let mut b = Aabb::EMPTY;
        t.iter().for_each(|v| b.grow_point(*v));
        (j as u32, b)
    });
    Bvh::over(boxes.collect())
}

const BINS: usize = 16;
/// The most primitives in a leaf (the GPU prepays a leaf's tests from its loop budget).
pub const MAX_LEAF: usize = 8;

/// The bounds of a finite shape (None for planes): [`Shape::bounds`].
pub fn bounds(shape: &Shape) -> Option<Aabb> {
    shape.bounds()
}

/// One node of the flattened tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Bounds of everything below.
    pub bounds: Aabb,
    /// First child (interior) or first entry of `refs` (leaf).
    pub first: u32,
    /// Entries of the leaf; 0 for an interior node.
    pub count: u32,
}

/// A BVH over some of a scene's objects.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    /// The nodes; node 0 is the root.
    pub nodes: Vec<Node>,
    /// Object indices (into `Scene::objects`) in leaf order.
    pub refs: Vec<u32>,
}

impl Bvh {
    /// Builds a tree over every finite object (spheres and triangles); an empty tree when
    /// there are none.
    pub fn build(objects: &[Object]) -> Bvh {
        Bvh::over(
            objects
                .iter()
                .enumerate()
                .filter_map(|(i, o)| o.shape.bounds().map(|b| (i as u32, b)))
                .collect(),
        )
    }

    /// Builds a tree over `items`, each an entry of `refs` and its box (the triangles of a
    /// mesh defined for instances; a scene's objects and instances, [`INSTANCE`] marking the
    /// latter).
    pub fn over(items: Vec<(u32, Aabb)>) -> Bvh {
        let mut items: Vec<(u32, Aabb, DVec3)> = items
            .into_iter()
            .map(|(r, b)| (r, b, (b.min + b.max) * 0.5))
            .collect();
        if items.is_empty() {
            return Bvh::default();
        }
        let mut nodes = vec![Node {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        }];
        // (node index, range of items) still to split.
        let mut todo = vec![(0usize, 0usize, items.len())];
        while let Some((node, lo, hi)) = todo.pop() {
            let mut b = Aabb::EMPTY;
            let mut cb = Aabb::EMPTY;
            for it in &items[lo..hi] {
                b.grow(&it.1);
                cb.grow_point(it.2);
            }
            nodes[node].bounds = b;
            let n = hi - lo;
            let split = if n <= MAX_LEAF {
                None
            } else {
                sah_split(&mut items[lo..hi], &cb, &b)
            };
            match split {
                Some(mid) => {
                    let left = nodes.len();
                    let empty = Node {
                        bounds: Aabb::EMPTY,
                        first: 0,
                        count: 0,
                    };
                    nodes.push(empty);
                    nodes.push(empty);
                    nodes[node].first = left as u32;
                    nodes[node].count = 0;
                    todo.push((left, lo, lo + mid));
                    todo.push((left + 1, lo + mid, hi));
                }
                None => {
                    nodes[node].first = lo as u32;
                    nodes[node].count = n as u32;
                }
            }
        }
        // A ray that passes within the tie tolerance of a triangle's edge hits it
        // (src/tracer/intersect.rs, triangle): each vertex of that grown triangle moves out by
        // TIE |2 v_j - v_k - v_l|, on each axis at most 2 TIE times the triangle's extent along
        // it. The grown triangle stays in its plane, so a wall's flat box stays flat (padded
        // across it, the box would hold the origin of every shadow ray leaving the wall, and
        // the meshes of `bench --meshes` tested 24% more triangles per ray). Every node's box
        // grows by 2 TIE times its own extents, which covers the triangles below it.
        for node in &mut nodes {
            let pad = 2.0 * crate::rules::TIE * (node.bounds.max - node.bounds.min);
            node.bounds.min -= pad;
            node.bounds.max += pad;
        }
        Bvh {
            nodes,
            refs: items.iter().map(|it| it.0).collect(),
        }
    }

    /// Calls `visit(object)` for every object in a leaf the ray reaches, nearest child first,
    /// with `t_max()` read before each box test; stops when `visit` returns true.
    pub fn traverse(
        &self,
        o: DVec3,
        d: DVec3,
        mut t_max: impl FnMut() -> f64,
        mut visit: impl FnMut(usize) -> bool,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let inv = DVec3::ONE / d;
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                for r in &self.refs[n.first as usize..(n.first + n.count) as usize] {
                    if visit(*r as usize) {
                        return;
                    }
                }
            } else {
                let (a, b) = (n.first as usize, n.first as usize + 1);
                let tm = t_max();
                let ha = self.nodes[a].bounds.hit(o, inv, tm);
                let hb = self.nodes[b].bounds.hit(o, inv, tm);
                match (ha, hb) {
                    (Some(ta), Some(tb)) => {
                        let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                        stack.push(far as u32);
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            match stack.pop() {
                Some(n) => node = n as usize,
                None => return,
            }
        }
    }

    /// The deepest path from the root, in nodes (the traversal stack needs at most this).
    pub fn depth(&self) -> usize {
        fn go(b: &Bvh, i: usize) -> usize {
            let n = &b.nodes[i];
            if n.count > 0 {
                1
            } else {
                1 + go(b, n.first as usize).max(go(b, n.first as usize + 1))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            go(self, 0)
        }
    }
}

/// Partitions `items` at the binned-SAH split of the centroid box `cb` (Wald 2007): 16 bins
/// on the widest axis. Returns the size of the left part, or None when a leaf is cheaper.
fn sah_split(items: &mut [(u32, Aabb, DVec3)], cb: &Aabb, b: &Aabb) -> Option<usize> {
    let ext = cb.max - cb.min;
    let axis = ext.max_position();
    let n = items.len();
    if ext[axis] <= 0.0 {
        // All centroids coincide: split in the middle so that leaves stay small.
        return (n > MAX_LEAF).then_some(n / 2);
    }
    let bin_of =
        |c: DVec3| (((c[axis] - cb.min[axis]) / ext[axis] * BINS as f64) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    let mut boxes = [Aabb::EMPTY; BINS];
    for it in items.iter() {
        let k = bin_of(it.2);
        counts[k] += 1;
        boxes[k].grow(&it.1);
    }
    // Sweep from the right, then from the left, for the cost of each of the 15 planes.
    let mut right_area = [0.0; BINS];
    let mut right_count = [0usize; BINS];
    let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
    for k in (1..BINS).rev() {
        acc.grow(&boxes[k]);
        cnt += counts[k];
        right_area[k] = acc.area();
        right_count[k] = cnt;
    }
    let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
    let mut best = (f64::INFINITY, 0);
    for k in 0..BINS - 1 {
        acc.grow(&boxes[k]);
        cnt += counts[k];
        if cnt == 0 || right_count[k + 1] == 0 {
            continue;
        }
        let cost = acc.area() * cnt as f64 + right_area[k + 1] * right_count[k + 1] as f64;
        if cost < best.0 {
            best = (cost, k);
        }
    }
    let leaf_cost = b.area() * n as f64;
    // A traversal step costs about one intersection test.
    if best.0.is_infinite() || (n <= 16 && best.0 + b.area() >= leaf_cost) {
        return (n > MAX_LEAF).then_some(n / 2);
    }
    let mut i = 0;
    for j in 0..n {
        if bin_of(items[j].2) <= best.1 {
            items.swap(i, j);
            i += 1;
        }
    }
    Some(i.clamp(1, n - 1))
}
