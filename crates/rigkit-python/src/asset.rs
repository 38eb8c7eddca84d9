//! Assets, skeletons, poses, clips and meshes as Python objects over the core's types.

use std::sync::Arc;

use crate::RigkitError;
use glam::{Affine3A, Quat, Vec3};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use rigkit::anim::{Clip as CoreClip, SamplingCache};
use rigkit::io::{Asset as CoreAsset, LoadOptions};
use rigkit::skin::{palette, Skin as CoreSkin, SkinnedMesh as CoreMesh};
use rigkit::{Skeleton as CoreSkeleton, Transform};

use crate::arrays::{affines, check_finite, floats, mat4_array, vec3_array};
use crate::{skinning, to_py};

/// Skinned positions and normals, (V,3) float32 each.
type Positions<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>);

/// A local pose: per joint translation (J,3), rotation quaternion xyzw (J,4) and scale (J,3).
#[pyclass(module = "rigkit")]
#[derive(Clone)]
pub struct Pose {
    pub joints: Vec<Transform>,
}

#[pymethods]
impl Pose {
    /// Builds a pose from (J,3) translations, (J,4) xyzw rotations (normalised here) and (J,3) scales.
    #[new]
    fn new(
        translations: &Bound<'_, PyAny>,
        rotations: &Bound<'_, PyAny>,
        scales: &Bound<'_, PyAny>,
    ) -> PyResult<Pose> {
        let t = floats(translations, "translations", &[None, Some(3)])?;
        let n = t.shape[0];
        let r = floats(rotations, "rotations", &[Some(n), Some(4)])?;
        let s = floats(scales, "scales", &[Some(n), Some(3)])?;
        for (name, f) in [("translations", &t), ("rotations", &r), ("scales", &s)] {
            check_finite(name, f.data())?;
        }
        let mut joints = Vec::with_capacity(n);
        for i in 0..n {
            let Some(rotation) =
                rigkit::math::unit_quat(Quat::from_slice(&r.data()[4 * i..4 * i + 4]))
            else {
                return Err(RigkitError::new_err(format!(
                    "rotations[{i}]: zero quaternion"
                )));
            };
            joints.push(Transform {
                translation: Vec3::from_slice(&t.data()[3 * i..]),
                rotation,
                scale: Vec3::from_slice(&s.data()[3 * i..]),
            });
        }
        Ok(Pose { joints })
    }

    /// (J,3) float32 translations.
    #[getter]
    fn translations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen({
            vec3_array(
                py,
                &self
                    .joints
                    .iter()
                    .map(|j| j.translation)
                    .collect::<Vec<_>>(),
            )
        }?)
    }

    /// (J,4) float32 rotations as quaternions x, y, z, w.
    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen({
            let flat: Vec<f32> = self
                .joints
                .iter()
                .flat_map(|j| j.rotation.to_array())
                .collect();
            PyArray1::from_vec(py, flat).reshape([self.joints.len(), 4])
        }?)
    }

    /// (J,3) float32 scales.
    #[getter]
    fn scales<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen({
            vec3_array(py, &self.joints.iter().map(|j| j.scale).collect::<Vec<_>>())
        }?)
    }

    fn __len__(&self) -> usize {
        self.joints.len()
    }

    fn __repr__(&self) -> String {
        format!("Pose({} joints)", self.joints.len())
    }
}

/// A joint hierarchy, parents stored before children.
#[pyclass(module = "rigkit")]
pub struct Skeleton {
    pub inner: Arc<CoreSkeleton>,
}

#[pymethods]
impl Skeleton {
    /// Joint names, in skeleton order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// (J,) int32 parent indices, -1 for roots; always `parents[i] < i` otherwise.
    #[getter]
    fn parents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i32>>> {
        crate::arrays::frozen({
            let p: Vec<i32> = (0..self.inner.len())
                .map(|i| self.inner.parent(i).map_or(-1, |p| p as i32))
                .collect();
            PyArray1::from_vec(py, p)
        })
    }

    /// The rest pose as a `Pose`.
    #[getter]
    fn rest_pose(&self) -> Pose {
        Pose {
            joints: self.inner.rest_pose().to_vec(),
        }
    }

    /// Index of the joint with this name (KeyError if there is none).
    fn index(&self, name: &str) -> PyResult<usize> {
        self.inner
            .find(name)
            .ok_or_else(|| crate::key_error(format!("no joint named '{name}'")))
    }

    /// Forward kinematics: model-space (J,4,4) float32 matrices of a local pose (default: rest).
    #[pyo3(signature = (local_pose=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        local_pose: Option<&Pose>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let local = local_pose.map_or(self.inner.rest_pose(), |p| &p.joints);
        let mut model = vec![Affine3A::IDENTITY; self.inner.len()];
        rigkit::pose::local_to_model(&self.inner, local, &mut model).map_err(to_py)?;
        mat4_array(py, &model)
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!("Skeleton({} joints)", self.inner.len())
    }
}

/// An animation clip over a skeleton.
#[pyclass(module = "rigkit")]
pub struct Clip {
    inner: Arc<CoreClip>,
    skeleton: Arc<CoreSkeleton>,
}

#[pymethods]
impl Clip {
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Seconds between the first and the last key.
    #[getter]
    fn duration(&self) -> f32 {
        self.inner.duration()
    }

    /// Time of the first key (clips need not start at 0).
    #[getter]
    fn start(&self) -> f32 {
        self.inner.start()
    }

    #[getter]
    fn end(&self) -> f32 {
        self.inner.end()
    }

    /// Joint names of the skeleton the clip animates.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.skeleton.names().to_vec()
    }

    /// Number of animated channels (translation, rotation and scale tracks).
    #[getter]
    fn channels(&self) -> usize {
        self.inner.track_count()
    }

    /// The local pose at time `t` (on the clip's key axis; wrapped into range when `loop`);
    /// joints without a track keep their rest transform.
    #[pyo3(signature = (t, r#loop=false))]
    fn sample(&self, t: f32, r#loop: bool) -> PyResult<Pose> {
        if !t.is_finite() {
            return Err(RigkitError::new_err(format!("t: {t} is not finite")));
        }
        let t = if r#loop { self.inner.wrap_time(t) } else { t };
        let mut joints = self.skeleton.rest_pose().to_vec();
        self.inner
            .sample(t, &mut SamplingCache::new(&self.inner), &mut joints)
            .map_err(to_py)?;
        Ok(Pose { joints })
    }

    fn __repr__(&self) -> String {
        format!(
            "Clip('{}', {:.3} s, {} channels)",
            self.inner.name,
            self.inner.duration(),
            self.inner.track_count()
        )
    }
}

/// A mesh primitive with its skin.
#[pyclass(module = "rigkit")]
pub struct SkinnedMesh {
    inner: Arc<CoreMesh>,
    skin: Option<Arc<CoreSkin>>,
}

#[pymethods]
impl SkinnedMesh {
    /// Name of the node that instances the mesh.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Mesh and primitive index in the file.
    #[getter]
    fn mesh(&self) -> usize {
        self.inner.mesh
    }

    #[getter]
    fn primitive(&self) -> usize {
        self.inner.primitive
    }

    /// (V,3) float32 bind-pose positions.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen(vec3_array(py, &self.inner.positions)?)
    }

    /// (V,3) float32 bind-pose normals, or (0,3) when the file has none.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen(vec3_array(py, &self.inner.normals)?)
    }

    /// (T,3) uint32 triangle indices.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        crate::arrays::frozen({
            PyArray1::from_slice(py, &self.inner.indices).reshape([self.inner.indices.len() / 3, 3])
        }?)
    }

    /// (V,K) uint16 palette indices (into the skin's joints).
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u16>>> {
        crate::arrays::frozen({
            let inf = &self.inner.influences;
            PyArray1::from_slice(py, inf.joints()).reshape([inf.vertex_count(), inf.width()])
        }?)
    }

    /// (V,K) float32 weights, normalised per vertex.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen({
            let inf = &self.inner.influences;
            PyArray1::from_slice(py, inf.weights()).reshape([inf.vertex_count(), inf.width()])
        }?)
    }

    /// Skeleton joint of each palette entry, or None for a rigid mesh.
    #[getter]
    fn skin_joints(&self) -> Option<Vec<u32>> {
        self.skin.as_ref().map(|s| s.joints.clone())
    }

    /// (K,4,4) float32 inverse bind matrices of the skin's palette entries (read-only), or None
    /// for a rigid mesh. Palette entry k is `model[skin_joints[k]] @ inverse_bind_matrices[k]`.
    #[getter]
    fn inverse_bind_matrices<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, PyArray3<f32>>>> {
        self.skin
            .as_ref()
            .map(|s| crate::arrays::frozen(mat4_array(py, &s.inverse_binds)?))
            .transpose()
    }

    /// The (K,4,4) float32 skinning palette for the skeleton's model-space matrices (J,4,4)
    /// from `Skeleton.fk`: what `rigkit.skin.lbs` and the other skinning functions take,
    /// with this mesh's `joints` and `weights`.
    fn palette<'py>(
        &self,
        py: Python<'py>,
        model_matrices: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let skin = self.skin.as_ref().ok_or_else(|| {
            RigkitError::new_err(format!("mesh '{}' has no skin", self.inner.name))
        })?;
        let model = affines(model_matrices, "model_matrices")?;
        let mut pal = vec![Affine3A::IDENTITY; skin.len()];
        palette(skin, &model, &mut pal).map_err(to_py)?;
        mat4_array(py, &pal)
    }

    /// Skins the mesh given the skeleton's model-space matrices (J,4,4) from `Skeleton.fk`.
    /// `method`: "lbs", "dqs", "cor" (centre of rotation: centres computed from the weights on
    /// each call) or "rigid". Returns `(positions (V,3), normals (V,3))` in world space.
    #[pyo3(signature = (model_matrices, method="lbs"))]
    fn skin<'py>(
        &self,
        py: Python<'py>,
        model_matrices: &Bound<'py, PyAny>,
        method: &str,
    ) -> PyResult<Positions<'py>> {
        let cor = method == "cor";
        let method = if cor {
            rigkit::skin::Method::Linear
        } else {
            skinning::method(method)?
        };
        let skin = self.skin.as_ref().ok_or_else(|| {
            RigkitError::new_err(format!("mesh '{}' has no skin", self.inner.name))
        })?;
        let model = affines(model_matrices, "model_matrices")?;
        let mut pal = vec![Affine3A::IDENTITY; skin.len()];
        palette(skin, &model, &mut pal).map_err(to_py)?;
        let normals = (!self.inner.normals.is_empty()).then_some(self.inner.normals.as_slice());
        let (p, n) = if cor {
            crate::weights::run_cor(
                py,
                &pal,
                &self.inner.influences,
                &self.inner.positions,
                &self.inner.indices,
                normals,
                None,
            )?
        } else {
            skinning::run(
                py,
                method,
                &pal,
                &self.inner.influences,
                &self.inner.positions,
                normals,
                None,
            )?
        };
        let n = match n {
            Some(n) => n,
            None => vec3_array(py, &[])?,
        };
        Ok((p, n))
    }

    fn __repr__(&self) -> String {
        format!(
            "SkinnedMesh('{}', {} vertices)",
            self.inner.name,
            self.inner.vertex_count()
        )
    }
}

/// Everything read from one file.
#[pyclass(module = "rigkit")]
pub struct Asset {
    skeleton: Arc<CoreSkeleton>,
    clips: Vec<Arc<CoreClip>>,
    meshes: Vec<(Arc<CoreMesh>, Option<Arc<CoreSkin>>)>,
    #[pyo3(get)]
    source: String,
}

#[pymethods]
impl Asset {
    /// The file's skeletons (one: for glTF the whole node hierarchy).
    #[getter]
    fn skeletons(&self) -> Vec<Skeleton> {
        vec![Skeleton {
            inner: self.skeleton.clone(),
        }]
    }

    #[getter]
    fn skeleton(&self) -> Skeleton {
        Skeleton {
            inner: self.skeleton.clone(),
        }
    }

    #[getter]
    fn clips(&self) -> Vec<Clip> {
        self.clips
            .iter()
            .map(|c| Clip {
                inner: c.clone(),
                skeleton: self.skeleton.clone(),
            })
            .collect()
    }

    #[getter]
    fn meshes(&self) -> Vec<SkinnedMesh> {
        self.meshes
            .iter()
            .map(|(m, s)| SkinnedMesh {
                inner: m.clone(),
                skin: s.clone(),
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Asset('{}': {} joints, {} meshes, {} clips)",
            self.source,
            self.skeleton.len(),
            self.meshes.len(),
            self.clips.len()
        )
    }
}

impl Asset {
    fn from_core(a: CoreAsset) -> Asset {
        let skins: Vec<Arc<CoreSkin>> = a.skins.into_iter().map(Arc::new).collect();
        let meshes = a.meshes.into_iter().map(|m| {
            let skin = m.skin.and_then(|k| skins.get(k).cloned());
            (Arc::new(m), skin)
        });
        Asset {
            skeleton: Arc::new(a.skeleton),
            clips: a.clips.into_iter().map(Arc::new).collect(),
            meshes: meshes.collect(),
            source: a.source,
        }
    }
}

/// Loads a .gltf, .glb, .bvh, .dae (Collada) or .fbx (binary or ASCII) file, by extension.
/// `bvh_scale` multiplies BVH offsets and positions (BVH has no unit; the others are read in
/// metres, Y up).
#[pyfunction]
#[pyo3(signature = (path, bvh_scale=1.0))]
fn load(py: Python<'_>, path: std::path::PathBuf, bvh_scale: f32) -> PyResult<Asset> {
    let options = LoadOptions {
        bvh_scale,
        ..Default::default()
    };
    let asset = py
        .detach(|| rigkit::io::load(&path, &options))
        .map_err(to_py)?;
    Ok(Asset::from_core(asset))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Pose>()?;
    m.add_class::<Skeleton>()?;
    m.add_class::<Clip>()?;
    m.add_class::<SkinnedMesh>()?;
    m.add_class::<Asset>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    Ok(())
}
