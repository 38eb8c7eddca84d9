//! UsdSkel export: the committed usd-core results (reference/usd/usd_validation.json, written by
//! reference/usd/validate_usd.py: all registered `pxr.UsdValidation` validators, and UsdSkel's
//! `ComputeSkinnedPoints` against `rigkit skin`) must show no validation error and skinning within
//! 1e-5 of the diagonal, for the `.usda` rigkit writes and for the `.usdc` the Python package
//! makes of it (`rigkit.usd`, usd-core's writer); and a written stage must state what the script
//! relied on.

mod common;

use serde_json::Value;

#[test]
fn committed_usd_core_results_pass() {
    let path = common::project_root().join("reference/usd/usd_validation.json");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert!(doc["validators"].as_u64().unwrap() >= 20, "validators ran");
    let models = doc["models"].as_array().unwrap();
    assert!(
        models.len() >= 15,
        "every shared glTF, FBX and Collada model"
    );
    let mut failures = Vec::new();
    for m in models {
        let name = m["model"].as_str().unwrap();
        let errors = m["validation_errors"].as_u64().unwrap();
        let worst = m["worst_error_over_diagonal"].as_f64().unwrap();
        println!("{name}: {errors} validation errors, skinning {worst:.2e} of the diagonal");
        if errors > 0 {
            failures.push(format!("{name}: {errors} validation errors"));
        }
        if worst > 1e-5 {
            failures.push(format!("{name}: skinning {worst:.2e} of the diagonal"));
        }
        let usdc = &m["usdc"];
        let c_errors = usdc["validation_errors"].as_u64().unwrap();
        let c_worst = usdc["worst_error_over_diagonal"].as_f64().unwrap();
        println!("{name} as .usdc: {c_errors} validation errors, skinning {c_worst:.2e}");
        if usdc["crate_format"] != Value::Bool(true) || c_errors > 0 || c_worst > 1e-5 {
            failures.push(format!("{name}: .usdc {usdc}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn stage_states_units_axis_and_skel_schema() {
    let Some(path) = common::data_file("gltf/CesiumMan.glb") else {
        println!("SKIP: shared data missing");
        return;
    };
    let asset = rigkit::io::gltf::load(&path).unwrap();
    let text = rigkit::io::usd::to_usda(&asset).unwrap();
    for needle in [
        "#usda 1.0",
        "metersPerUnit = 1",
        "upAxis = \"Y\"",
        "def SkelRoot \"Root\"",
        "def Skeleton \"Skel0\"",
        "uniform matrix4d[] bindTransforms",
        "uniform matrix4d[] restTransforms",
        "def SkelAnimation \"Anim0\"",
        "quatf[] rotations.timeSamples",
        "primvars:skel:jointIndices",
        "primvars:skel:jointWeights",
        "normal3f[] normals",
        "texCoord2f[] primvars:st",
        "rel skel:skeleton = </Root/Skel0>",
    ] {
        assert!(text.contains(needle), "missing {needle}");
    }
    // Refuses what it does not write, before writing anything, naming the Python route.
    let out = std::env::temp_dir().join("rigkit_usd_test.usdc");
    let e = rigkit::io::usd::save(&out, &asset).unwrap_err().to_string();
    assert!(e.contains("python -m rigkit.usd"), "{e}");
    assert!(!out.exists());
}
