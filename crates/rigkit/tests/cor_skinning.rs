//! Centre-of-rotation skinning on the seed's cylinder: the twisted ring keeps its radius (LBS
//! collapses it), the 90° bend does not bulge (DQS does), the fast centres match the exact sum,
//! and the output is bit-identical at 1 and 2 threads.

use glam::{Affine3A, Vec3};
use rigkit::pose::local_to_model;
use rigkit::procedural::Cylinder;
use rigkit::skin::cor::{centres, centres_exact, deform_cor};
use rigkit::skin::{palette, Method, SkinningJob};

struct Posed {
    palette: Vec<Affine3A>,
    asset: rigkit::io::Asset,
}

fn posed(bend: f32, twist: f32) -> Posed {
    let c = Cylinder::DEMO;
    let asset = c.asset().unwrap();
    let pose = c.bend_twist_pose(bend, twist).unwrap();
    let mut world = vec![Affine3A::IDENTITY; c.bones];
    local_to_model(&asset.skeleton, &pose, &mut world).unwrap();
    let mut pal = vec![Affine3A::IDENTITY; c.bones];
    palette(&asset.skins[0], &world, &mut pal).unwrap();
    Posed {
        palette: pal,
        asset,
    }
}

fn skin(p: &Posed, method: Method, threads: usize) -> Vec<Vec3> {
    let m = &p.asset.meshes[0];
    let mut out = vec![Vec3::ZERO; m.positions.len()];
    let mut normals = vec![Vec3::ZERO; m.normals.len()];
    if method == Method::Cor {
        let cs = centres(&m.positions, &m.indices, &m.influences).unwrap();
        deform_cor(
            threads,
            &p.palette,
            &m.influences,
            &cs,
            &m.positions,
            &m.normals,
            &mut out,
            &mut normals,
        )
        .unwrap();
    } else {
        SkinningJob {
            threads,
            method,
            palette: &p.palette,
            influences: &m.influences,
            positions: &m.positions,
            normals: &m.normals,
            out_positions: &mut out,
            out_normals: &mut normals,
        }
        .run()
        .unwrap();
    }
    out
}

/// The 10,050-vertex cylinder of `rigkit.bench.twisted_cylinder` (and of the libigl figures in
/// the issue): 201 rings × 50 segments, radius 0.1, length 1 along +X, three bones of 1/3, hat
/// weights (1 on a bone, falling to 0 over 0.05 beyond its ends, + 0.001, normalised).
struct Bench {
    positions: Vec<Vec3>,
    indices: Vec<u32>,
    influences: rigkit::skin::Influences,
}

const RADIUS: f32 = 0.1;

fn bench_cylinder() -> Bench {
    let (rings, segments) = (201usize, 50usize);
    let mut positions = Vec::new();
    let (mut joints, mut weights) = (Vec::new(), Vec::new());
    for r in 0..rings {
        let x = r as f32 / 200.0;
        for s in 0..segments {
            let a = std::f32::consts::TAU * s as f32 / segments as f32;
            positions.push(Vec3::new(x, RADIUS * a.cos(), RADIUS * a.sin()));
            let mut w = [0.0f32; 3];
            for (b, wb) in w.iter_mut().enumerate() {
                let (lo, hi) = (b as f32 / 3.0, (b + 1) as f32 / 3.0);
                let d = (lo - x).max(x - hi).max(0.0);
                *wb = (1.0 - d / 0.05).clamp(0.0, 1.0) + 1e-3;
            }
            joints.extend_from_slice(&[0u16, 1, 2]);
            weights.extend_from_slice(&w);
        }
    }
    let mut indices = Vec::new();
    for r in 0..rings - 1 {
        for s in 0..segments {
            let a = (r * segments + s) as u32;
            let b = (r * segments + (s + 1) % segments) as u32;
            let n = segments as u32;
            indices.extend_from_slice(&[a, b, b + n, a, b + n, a + n]);
        }
    }
    let influences = rigkit::skin::Influences::new(3, joints, weights, 3).unwrap();
    Bench {
        positions,
        indices,
        influences,
    }
}

/// World matrices of the three joints (at x = 0, 1/3, 2/3) bent by `bend` about +Z at joint 1
/// and twisted by `twist` about the bone's own axis at joint 2, and the palette.
fn bench_pose(bend: f32, twist: f32) -> ([Affine3A; 3], Vec<Affine3A>) {
    let step = Affine3A::from_translation(Vec3::X / 3.0);
    let w0 = Affine3A::IDENTITY;
    let w1 = step * Affine3A::from_rotation_z(bend);
    let w2 = w1 * step * Affine3A::from_rotation_x(twist);
    let world = [w0, w1, w2];
    let pal = (0..3)
        .map(|j| world[j] * Affine3A::from_translation(-Vec3::X * (j as f32 / 3.0)))
        .collect();
    (world, pal)
}

fn bench_skin(b: &Bench, pal: &[Affine3A], method: Method) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; b.positions.len()];
    if method == Method::Cor {
        let cs = centres(&b.positions, &b.indices, &b.influences).unwrap();
        deform_cor(
            1,
            pal,
            &b.influences,
            &cs,
            &b.positions,
            &[],
            &mut out,
            &mut [],
        )
        .unwrap();
    } else {
        SkinningJob {
            threads: 1,
            method,
            palette: pal,
            influences: &b.influences,
            positions: &b.positions,
            normals: &[],
            out_positions: &mut out,
            out_normals: &mut [],
        }
        .run()
        .unwrap();
    }
    out
}

/// Mean distance of the ring nearest joint 2 (x = 0.665) from the twist axis, over the radius.
fn twist_radius(b: &Bench, method: Method) -> f32 {
    let (world, pal) = bench_pose(std::f32::consts::FRAC_PI_2, std::f32::consts::PI * 0.999);
    let out = bench_skin(b, &pal, method);
    let centre = Vec3::from(world[2].translation);
    let axis = world[1].transform_vector3(Vec3::X).normalize();
    let ring = 133 * 50..134 * 50;
    out[ring.clone()]
        .iter()
        .map(|&q| (q - centre).reject_from_normalized(axis).length())
        .sum::<f32>()
        / ring.len() as f32
        / RADIUS
}

/// Largest distance of a vertex from the bent skeleton (the polyline through the joints and the
/// tip), over the radius: the bulge on the outside of the 90° bend.
fn bend_bulge(b: &Bench, method: Method) -> f32 {
    let (world, pal) = bench_pose(std::f32::consts::FRAC_PI_2, 0.0);
    let out = bench_skin(b, &pal, method);
    let j = |i: usize| Vec3::from(world[i].translation);
    let tip = world[2].transform_point3(Vec3::X / 3.0);
    let segs = [(j(0), j(1)), (j(1), j(2)), (j(2), tip)];
    let dist = |q: Vec3| {
        segs.iter()
            .map(|&(a, b)| {
                let ab = b - a;
                let t = ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                q.distance(a + ab * t)
            })
            .fold(f32::INFINITY, f32::min)
    };
    out.iter().map(|&q| dist(q)).fold(0.0, f32::max) / RADIUS
}

#[test]
fn twist_keeps_the_ring_and_bend_does_not_bulge() {
    let b = bench_cylinder();
    let (lbs, dqs, cor) = (
        twist_radius(&b, Method::Linear),
        twist_radius(&b, Method::DualQuat),
        twist_radius(&b, Method::Cor),
    );
    let (b_lbs, b_dqs, b_cor) = (
        bend_bulge(&b, Method::Linear),
        bend_bulge(&b, Method::DualQuat),
        bend_bulge(&b, Method::Cor),
    );
    println!(
        "twisted ring radius: LBS {:.1}%, DQS {:.1}%, CoR {:.1}%; 90° bend bulge: LBS {b_lbs:.3}x, \
         DQS {b_dqs:.3}x, CoR {b_cor:.3}x",
        lbs * 100.0,
        dqs * 100.0,
        cor * 100.0
    );
    assert!(lbs < 0.10, "LBS {lbs}");
    assert!(cor >= 0.97, "CoR twisted ring keeps {:.1}%", cor * 100.0);
    assert!(b_dqs > 1.06, "DQS should bulge: {b_dqs}");
    assert!(b_cor <= 1.06, "CoR bulge {b_cor}");
}

#[test]
fn fast_centres_match_the_exact_sum() {
    // A coarse cylinder, so that the O(n × triangles) sum is quick.
    let c = Cylinder {
        rings: 31,
        segments: 12,
        radius: 0.25,
        length: 3.0,
        bones: 3,
    };
    let asset = c.asset().unwrap();
    let m = &asset.meshes[0];
    let fast = centres(&m.positions, &m.indices, &m.influences).unwrap();
    let exact = centres_exact(&m.positions, &m.indices, &m.influences).unwrap();
    let worst = fast
        .iter()
        .zip(&exact)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(
        worst < 1e-2 * c.radius,
        "fast and exact centres differ by {worst}"
    );
    // Blended vertices get a centre on the axis, near their own height (the ring is symmetric).
    let k = 10 * c.segments; // ring 10, y = 1.0, on joint 1
    assert!(
        exact[k].x.abs() < 1e-4 && exact[k].z.abs() < 1e-4,
        "{:?}",
        exact[k]
    );
    assert!((exact[k].y - 1.0).abs() < 0.1, "{:?}", exact[k]);
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let p = posed(1.0, 2.0);
    let one = skin(&p, Method::Cor, 1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let two = pool.install(|| skin(&p, Method::Cor, 2));
    assert!(one
        .iter()
        .zip(&two)
        .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)));
    // The plain deformer refuses CoR (it has no centres).
    let m = &p.asset.meshes[0];
    let mut out = vec![Vec3::ZERO; m.positions.len()];
    let err = SkinningJob {
        threads: 1,
        method: Method::Cor,
        palette: &p.palette,
        influences: &m.influences,
        positions: &m.positions,
        normals: &[],
        out_positions: &mut out,
        out_normals: &mut [],
    }
    .run()
    .unwrap_err();
    assert!(err.to_string().contains("centres"));
}
