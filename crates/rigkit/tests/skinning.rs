//! The deformers against a plain f64 reference written here from the definitions (LBS: weighted
//! matrix sum; DQS: Kavan's blend with the running-sum hemisphere rule, scale/shear split by a
//! polar decomposition; rigid: the largest weight), plus closed-form cases and bad input.

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};
use rigkit::rng::Rng;
use rigkit::skin::{deform, Influences, Method};

/// A point of the cube [-r, r)³.
fn vec3(rng: &mut Rng, r: f32) -> Vec3 {
    Vec3::new(rng.range(-r, r), rng.range(-r, r), rng.range(-r, r))
}

/// A rotation from a random quaternion of the cube [-1, 1)⁴, normalised.
fn quat(rng: &mut Rng) -> Quat {
    Quat::from_xyzw(
        rng.symmetric(),
        rng.symmetric(),
        rng.symmetric(),
        rng.symmetric(),
    )
    .normalize()
}

type M3 = [[f64; 3]; 3]; // rows
type V3 = [f64; 3];

/// A palette matrix in f64: rows of the 3×3 and the translation.
fn to_f64(a: &Affine3A) -> (M3, V3) {
    let c = a.matrix3.to_cols_array_2d();
    let m = [0, 1, 2].map(|r| [0, 1, 2].map(|col| c[col][r] as f64));
    (
        m,
        [
            a.translation.x as f64,
            a.translation.y as f64,
            a.translation.z as f64,
        ],
    )
}
fn v64(v: Vec3) -> V3 {
    [v.x as f64, v.y as f64, v.z as f64]
}
fn mul_mv(m: &M3, v: V3) -> V3 {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}
fn mul_mm(a: &M3, b: &M3) -> M3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}
fn transpose(m: &M3) -> M3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[c][r]))
}
fn normalize(v: V3) -> V3 {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / l)
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Rotation of the polar decomposition by Higham's iteration `R ← (R + R⁻ᵀ)/2`.
fn polar_rotation(m: &M3) -> M3 {
    let mut r = *m;
    for _ in 0..100 {
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        // Inverse transpose = cofactor matrix / det.
        let cof = [0, 1, 2].map(|i| {
            [0, 1, 2].map(|j| {
                let (i1, i2, j1, j2) = ((i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3);
                r[i1][j1] * r[i2][j2] - r[i1][j2] * r[i2][j1]
            })
        });
        r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| 0.5 * (r[i][j] + cof[i][j] / det)));
    }
    r
}

/// Quaternion `[x, y, z, w]` of a rotation matrix (Shepperd's method).
fn quat_of(m: &M3) -> [f64; 4] {
    let tr = m[0][0] + m[1][1] + m[2][2];
    if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            (m[2][1] - m[1][2]) / s,
            (m[0][2] - m[2][0]) / s,
            (m[1][0] - m[0][1]) / s,
            0.25 * s,
        ]
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (m[0][1] + m[1][0]) / s,
            (m[0][2] + m[2][0]) / s,
            (m[2][1] - m[1][2]) / s,
        ]
    } else if m[1][1] > m[2][2] {
        let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
        [
            (m[0][1] + m[1][0]) / s,
            0.25 * s,
            (m[1][2] + m[2][1]) / s,
            (m[0][2] - m[2][0]) / s,
        ]
    } else {
        let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
        [
            (m[0][2] + m[2][0]) / s,
            (m[1][2] + m[2][1]) / s,
            0.25 * s,
            (m[1][0] - m[0][1]) / s,
        ]
    }
}

fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}
fn qconj(q: [f64; 4]) -> [f64; 4] {
    [-q[0], -q[1], -q[2], q[3]]
}
fn qrotate(q: [f64; 4], v: V3) -> V3 {
    let r = qmul(qmul(q, [v[0], v[1], v[2], 0.0]), qconj(q));
    [r[0], r[1], r[2]]
}

/// The reference deformer: one vertex at a time, in f64, straight from the definitions.
fn reference(
    method: Method,
    palette: &[Affine3A],
    inf: &Influences,
    p: &[Vec3],
    n: &[Vec3],
) -> (Vec<V3>, Vec<V3>) {
    let w = inf.width();
    let pal: Vec<(M3, V3)> = palette.iter().map(to_f64).collect();
    let mut out = (Vec::new(), Vec::new());
    for v in 0..p.len() {
        let js = &inf.joints()[v * w..v * w + w];
        let ws = &inf.weights()[v * w..v * w + w];
        let (pv, nv) = (v64(p[v]), v64(n[v]));
        let (po, no) = match method {
            Method::Rigid => {
                let mut best = 0;
                for k in 0..w {
                    if ws[k] > ws[best] {
                        best = k;
                    }
                }
                let (m, t) = &pal[js[best] as usize];
                (add(mul_mv(m, pv), *t), normalize(mul_mv(m, nv)))
            }
            Method::Linear => {
                let mut m = [[0.0; 3]; 3];
                let mut t = [0.0; 3];
                for k in 0..w {
                    let (mj, tj) = &pal[js[k] as usize];
                    for r in 0..3 {
                        t[r] += ws[k] as f64 * tj[r];
                        for c in 0..3 {
                            m[r][c] += ws[k] as f64 * mj[r][c];
                        }
                    }
                }
                (add(mul_mv(&m, pv), t), normalize(mul_mv(&m, nv)))
            }
            Method::DualQuat => {
                let mut real = [0.0; 4];
                let mut dual = [0.0; 4];
                let mut s = [[0.0; 3]; 3];
                let mut scaled = false;
                for k in 0..w {
                    let (mj, tj) = &pal[js[k] as usize];
                    let r = polar_rotation(mj);
                    let sj = mul_mm(&transpose(&r), mj);
                    let q = quat_of(&r);
                    let d = qmul([tj[0], tj[1], tj[2], 0.0], q).map(|x| 0.5 * x);
                    let dot: f64 = (0..4).map(|i| real[i] * q[i]).sum();
                    let wk = if dot < 0.0 {
                        -(ws[k] as f64)
                    } else {
                        ws[k] as f64
                    };
                    for i in 0..4 {
                        real[i] += wk * q[i];
                        dual[i] += wk * d[i];
                    }
                    for r in 0..3 {
                        for c in 0..3 {
                            s[r][c] += ws[k] as f64 * sj[r][c];
                            scaled |=
                                ((sj[r][c] - if r == c { 1.0 } else { 0.0 }) as f64).abs() > 1e-4;
                        }
                    }
                }
                let len = real.iter().map(|x| x * x).sum::<f64>().sqrt();
                let rn = real.map(|x| x / len);
                let dn = dual.map(|x| x / len);
                let t = qmul(dn, qconj(rn));
                let t = [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]];
                let normal = qrotate(rn, mul_mv(&s, nv));
                (
                    add(qrotate(rn, mul_mv(&s, pv)), t),
                    if scaled { normalize(normal) } else { normal },
                )
            }
            Method::Cor => unreachable!("CoR is tested in tests/cor_skinning.rs"),
        };
        out.0.push(po);
        out.1.push(no);
    }
    out
}

/// A random palette of `joints` rigid motions, or with scale and shear as well.
fn random_palette(rng: &mut Rng, joints: usize, scaled: bool) -> Vec<Affine3A> {
    (0..joints)
        .map(|_| {
            let r = Mat3A::from_quat(quat(rng));
            let s = if scaled {
                let d = Vec3::new(
                    rng.range(0.5, 2.0),
                    rng.range(0.5, 2.0),
                    rng.range(0.5, 2.0),
                );
                let shear = Mat3A::from_cols(
                    Vec3A::X,
                    Vec3A::new(rng.range(-0.3, 0.3), 1.0, 0.0),
                    Vec3A::Z,
                );
                Mat3A::from_diagonal(d) * shear
            } else {
                Mat3A::IDENTITY
            };
            Affine3A {
                matrix3: r * s,
                translation: vec3(rng, 2.0).into(),
            }
        })
        .collect()
}

fn random_influences(rng: &mut Rng, vertices: usize, width: usize, joints: usize) -> Influences {
    let js = (0..vertices * width)
        .map(|_| (rng.next_f64() * joints as f64) as u16)
        .collect();
    // Some zero weights, as files have.
    let ws = (0..vertices * width)
        .map(|i| {
            if i % width != 0 && rng.next_f64() < 0.2 {
                0.0
            } else {
                rng.next_f32() + 0.01
            }
        })
        .collect();
    Influences::new(width, js, ws, joints).unwrap()
}

fn run(
    method: Method,
    palette: &[Affine3A],
    inf: &Influences,
    p: &[Vec3],
    n: &[Vec3],
) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut op = vec![Vec3::ZERO; p.len()];
    let mut on = vec![Vec3::ZERO; n.len()];
    deform(method, palette, inf, p, n, &mut op, &mut on).unwrap();
    (op, on)
}

fn max_error(a: &[Vec3], b: &[V3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            (0..3)
                .map(|i| (a[i] as f64 - b[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn every_method_and_width_matches_the_f64_reference() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    // Two full parallel blocks and a partial one, ending in a group of fewer than four vertices.
    let vertices = 4503;
    let mut worst = 0.0f64;
    // 12 joints: the palettes that the AVX2 and AVX-512 DQS keep in registers.
    for (scaled, joints) in [(false, 64), (true, 64), (false, 12)] {
        let palette = random_palette(&mut rng, joints, scaled);
        for width in [1, 3, 4, 5, 8, 12] {
            let inf = random_influences(&mut rng, vertices, width, joints);
            let p: Vec<Vec3> = (0..vertices).map(|_| vec3(&mut rng, 1.0)).collect();
            let n: Vec<Vec3> = (0..vertices)
                .map(|_| vec3(&mut rng, 1.0).normalize())
                .collect();
            for method in [Method::Rigid, Method::Linear, Method::DualQuat] {
                let (op, on) = run(method, &palette, &inf, &p, &n);
                let (rp, rn) = reference(method, &palette, &inf, &p, &n);
                let (ep, en) = (max_error(&op, &rp), max_error(&on, &rn));
                // Positions are O(5) here; f32 carries ~6e-8 relative per operation.
                assert!(
                    ep < 2e-5 && en < 2e-5,
                    "{method} width {width} scaled {scaled}: position error {ep:e}, normal error {en:e}"
                );
                worst = worst.max(ep).max(en);
                // Without normals, the positions are the same bits.
                let (op2, _) = run(method, &palette, &inf, &p, &[]);
                assert_eq!(op, op2);
            }
        }
    }
    eprintln!("largest difference from the f64 reference: {worst:e}");
}

#[test]
fn dqs_of_a_single_influence_is_the_rigid_transform() {
    let mut rng = Rng(7);
    let palette = random_palette(&mut rng, 16, false);
    let vertices = 300;
    // Width 4 with one non-zero weight per vertex.
    let js = (0..vertices * 4)
        .map(|_| (rng.next_f64() * 16.0) as u16)
        .collect();
    let ws = (0..vertices * 4)
        .map(|i| if i % 4 == 1 { 1.0 } else { 0.0 })
        .collect();
    let inf = Influences::new(4, js, ws, 16).unwrap();
    let p: Vec<Vec3> = (0..vertices).map(|_| vec3(&mut rng, 3.0)).collect();
    let n: Vec<Vec3> = (0..vertices)
        .map(|_| vec3(&mut rng, 1.0).normalize())
        .collect();
    let (op, on) = run(Method::DualQuat, &palette, &inf, &p, &n);
    for v in 0..vertices {
        let m = &palette[inf.joints()[v * 4 + 1] as usize];
        assert!(
            op[v].abs_diff_eq(m.transform_point3(p[v]), 1e-5),
            "vertex {v}"
        );
        assert!(
            on[v].abs_diff_eq(m.transform_vector3(n[v]), 1e-5),
            "vertex {v}"
        );
    }
}

#[test]
fn antipodal_rotations_blend_along_the_short_arc() {
    // Rotations of +170° and -170° about z are 20° apart; their quaternions have a negative dot
    // product. The halfway blend is the 180° rotation; without the hemisphere rule it would be 0°.
    let a = Affine3A::from_rotation_z(170f32.to_radians());
    let b = Affine3A::from_rotation_z(-170f32.to_radians());
    let inf = Influences::new(2, vec![0, 1], vec![0.5, 0.5], 2).unwrap();
    let (op, on) = run(Method::DualQuat, &[a, b], &inf, &[Vec3::X], &[Vec3::Y]);
    assert!(op[0].abs_diff_eq(-Vec3::X, 1e-6), "{}", op[0]);
    assert!(on[0].abs_diff_eq(-Vec3::Y, 1e-6), "{}", on[0]);
    // Same with the second quaternion's sign flipped by the order of the influences.
    let inf = Influences::new(2, vec![1, 0], vec![0.5, 0.5], 2).unwrap();
    let (op, _) = run(Method::DualQuat, &[a, b], &inf, &[Vec3::X], &[]);
    assert!(op[0].abs_diff_eq(-Vec3::X, 1e-6), "{}", op[0]);
}

#[test]
fn bit_identical_for_one_and_two_threads() {
    let mut rng = Rng(99);
    let palette = random_palette(&mut rng, 64, false);
    let inf = random_influences(&mut rng, 10_000, 4, 64);
    let p: Vec<Vec3> = (0..10_000).map(|_| vec3(&mut rng, 1.0)).collect();
    let n: Vec<Vec3> = (0..10_000)
        .map(|_| vec3(&mut rng, 1.0).normalize())
        .collect();
    for method in [Method::Rigid, Method::Linear, Method::DualQuat] {
        let on = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| run(method, &palette, &inf, &p, &n))
        };
        let (a, b) = (on(1), on(2));
        assert!(a
            .0
            .iter()
            .zip(&b.0)
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
        assert!(a
            .1
            .iter()
            .zip(&b.1)
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
    }
}

#[test]
fn bad_input_is_an_error() {
    let inf = Influences::new(2, vec![0, 3, 1, 2], vec![0.5, 0.5, 1.0, 0.0], 4).unwrap();
    let p = [Vec3::X, Vec3::Y];
    let mut out = [Vec3::ZERO; 2];
    let palette = [Affine3A::IDENTITY; 4];
    for method in [Method::Rigid, Method::Linear, Method::DualQuat] {
        // Joint 3 is beyond a palette of 3.
        let e = deform(method, &palette[..3], &inf, &p, &[], &mut out, &mut []).unwrap_err();
        assert!(e.to_string().contains("palette"), "{e}");
        // Length mismatches.
        assert!(deform(method, &palette, &inf, &p[..1], &[], &mut out[..1], &mut []).is_err());
        assert!(deform(method, &palette, &inf, &p, &[], &mut out[..1], &mut []).is_err());
        assert!(deform(method, &palette, &inf, &p, &p, &mut out.clone(), &mut []).is_err());
        assert!(deform(
            method,
            &palette,
            &inf,
            &p,
            &p[..1],
            &mut out.clone(),
            &mut [Vec3::ZERO]
        )
        .is_err());
        // A NaN in the palette.
        let mut nan = palette;
        nan[2].translation.y = f32::NAN;
        let e = deform(method, &nan, &inf, &p, &[], &mut out, &mut []).unwrap_err();
        assert!(e.to_string().contains("palette matrix 2"), "{e}");
        assert!(deform(method, &palette, &inf, &p, &[], &mut out, &mut []).is_ok());
    }
    assert_eq!("lbs".parse::<Method>().ok(), Some(Method::Linear));
    assert_eq!("dqs".parse::<Method>().ok(), Some(Method::DualQuat));
    assert_eq!("rigid".parse::<Method>().ok(), Some(Method::Rigid));
    assert!("LBS!".parse::<Method>().is_err());
}

#[test]
fn zero_scale_palette_entries_collapse_without_nan() {
    // glTF files hide parts by scaling a joint to zero; DQS must not divide by that scale.
    let zero = Affine3A::from_scale_rotation_translation(
        Vec3::ZERO,
        Quat::from_rotation_y(1.0),
        Vec3::new(1.0, 2.0, 3.0),
    );
    let inf = Influences::new(2, vec![0, 1], vec![0.5, 0.5], 2).unwrap();
    let (op, on) = run(
        Method::DualQuat,
        &[zero, Affine3A::IDENTITY],
        &inf,
        &[Vec3::X],
        &[Vec3::Y],
    );
    assert!(op[0].is_finite() && on[0].is_finite(), "{op:?} {on:?}");
}

mod cylinder {
    use super::*;
    use rigkit::pose::local_to_model;
    use rigkit::procedural::Cylinder;

    /// Mean distance of a ring's vertices from the line through `center` along `axis`.
    fn ring_radius(points: &[Vec3], center: Vec3, axis: Vec3) -> f32 {
        let axis = axis.normalize();
        points
            .iter()
            .map(|&p| (p - center).reject_from_normalized(axis).length())
            .sum::<f32>()
            / points.len() as f32
    }

    #[test]
    fn lbs_collapses_the_twisted_joint_and_dqs_keeps_its_radius() {
        let c = Cylinder::DEMO;
        let asset = c.asset().unwrap();
        let pose = c.demo_pose().unwrap();
        let mut world = vec![Affine3A::IDENTITY; c.bones];
        local_to_model(&asset.skeleton, &pose, &mut world).unwrap();
        let twist_joint = c.bones - 1;
        let ring = c.ring(c.ring_at_joint(twist_joint).unwrap());
        // The twist is about the bone's own axis, so the bone above and below share this axis.
        let center = Vec3::from(world[twist_joint].translation);
        let axis = world[twist_joint - 1].transform_vector3(Vec3::Y);
        let radius = |method| {
            let out = asset.skin_meshes(&pose, method).unwrap();
            ring_radius(&out[0].positions[ring.clone()], center, axis) / c.radius
        };
        let (lbs, dqs) = (radius(Method::Linear), radius(Method::DualQuat));
        eprintln!(
            "twisted ring keeps {:.4}% of its radius under LBS, {:.4}% under DQS",
            lbs * 100.0,
            dqs * 100.0
        );
        // Closed form: ½(p + R₁₈₀ p) has no radial part; DQS twists the ring rigidly by 90°.
        assert!(
            lbs < 0.10,
            "LBS ring keeps {:.1}% of its radius",
            lbs * 100.0
        );
        assert!(
            dqs >= 0.99,
            "DQS ring keeps {:.1}% of its radius",
            dqs * 100.0
        );
        // The bent joint: DQS keeps it round too.
        let bend_ring = c.ring(c.ring_at_joint(1).unwrap());
        let out = asset.skin_meshes(&pose, Method::DualQuat).unwrap();
        let pts = &out[0].positions[bend_ring];
        let centroid = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
        let mean = pts.iter().map(|p| (*p - centroid).length()).sum::<f32>() / pts.len() as f32;
        assert!(
            (mean / c.radius - 1.0).abs() < 0.01,
            "bent ring radius {mean}"
        );
    }

    #[test]
    fn weights_follow_the_documented_smoothstep_hats() {
        let c = Cylinder {
            rings: 31,
            segments: 4,
            radius: 1.0,
            length: 3.0,
            bones: 3,
        };
        let asset = c.asset().unwrap();
        let inf = &asset.meshes[0].influences;
        assert_eq!(inf.width(), 2);
        let s = |x: f64| {
            if x > 0.0 {
                x * x * (3.0 - 2.0 * x)
            } else {
                0.0
            }
        };
        for k in 0..c.rings {
            let y = k as f64 * 0.1;
            let v = k * c.segments;
            let mut w = [0.0f64; 3];
            for slot in 0..2 {
                w[inf.joints()[v * 2 + slot] as usize] += inf.weights()[v * 2 + slot] as f64;
            }
            // Hats around bone midpoints 0.5, 1.5, 2.5; the end bones keep weight 1 beyond theirs.
            let mut expect = [0, 1, 2].map(|i| s(1.0 - (y - (i as f64 + 0.5)).abs()));
            if y < 0.5 {
                expect = [1.0, 0.0, 0.0];
            }
            if y > 2.5 {
                expect = [0.0, 0.0, 1.0];
            }
            for i in 0..3 {
                assert!(
                    (w[i] - expect[i]).abs() < 1e-5,
                    "ring {k} bone {i}: {} vs {}",
                    w[i],
                    expect[i]
                );
            }
        }
    }

    #[test]
    fn the_rest_pose_reproduces_the_bind_shape() {
        let c = Cylinder {
            rings: 10,
            segments: 8,
            radius: 0.5,
            length: 2.0,
            bones: 4,
        };
        let asset = c.asset().unwrap();
        for method in [Method::Rigid, Method::Linear, Method::DualQuat] {
            let out = asset
                .skin_meshes(asset.skeleton.rest_pose(), method)
                .unwrap();
            assert_eq!(out.len(), 1);
            for (a, b) in out[0].positions.iter().zip(&asset.meshes[0].positions) {
                assert!(a.abs_diff_eq(*b, 1e-6));
            }
        }
        assert!(Cylinder { bones: 0, ..c }.asset().is_err());
        assert!(Cylinder {
            radius: f32::NAN,
            ..c
        }
        .asset()
        .is_err());
        assert!(Cylinder { bones: 2, ..c }.demo_pose().is_err());
        assert!(asset
            .skin_meshes(&asset.skeleton.rest_pose()[..2], Method::Linear)
            .is_err());
    }
}

/// Weights whose sum is subnormal (reciprocal overflows) or overflows f32 (reciprocal is zero)
/// still normalise to weights that sum to one (found by the glTF fuzzer's export round trip).
#[test]
fn extreme_weight_sums_normalise() {
    for (w, expected) in [
        ([1e-40f32, 1e-40], [0.5f32, 0.5]),
        ([3e38, 1e38], [0.75, 0.25]),
        ([1e-45, 0.0], [1.0, 0.0]),
    ] {
        let inf = Influences::new(2, vec![0, 1], w.to_vec(), 2).unwrap();
        let got = inf.weights();
        assert!(
            got.iter()
                .zip(&expected)
                .all(|(g, e)| (g - e).abs() <= 1e-6),
            "{w:?} -> {got:?}"
        );
    }
}
