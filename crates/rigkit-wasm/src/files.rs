//! Files opened together in the browser (picked or dropped at once): the companions of the file
//! being loaded, e.g. the `.bin` buffers a `.gltf` names by URI.

use wasm_bindgen::prelude::*;

#[wasm_bindgen]
#[derive(Default)]
pub struct Files {
    files: Vec<(String, Vec<u8>)>,
}

#[wasm_bindgen]
impl Files {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Files {
        Files::default()
    }

    /// Adds a file by its name (no directory: browsers give none).
    pub fn add(&mut self, name: String, bytes: Vec<u8>) {
        self.files.push((name, bytes));
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

impl Files {
    pub(crate) fn as_slice(&self) -> &[(String, Vec<u8>)] {
        &self.files
    }
}

/// The relative URIs a `.gltf` document's buffers and images name, as the page should fetch
/// them beside it (`rigkit::io::gltf::external_uris`: percent-decoded, dot segments removed,
/// sorted, without `data:`, absolute or climbing URIs); none for bytes that are not JSON.
#[wasm_bindgen]
pub fn gltf_external_uris(json: &[u8]) -> Vec<String> {
    rigkit::io::gltf::external_uris(json)
}
