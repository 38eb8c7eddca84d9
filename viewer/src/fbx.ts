// FBX files in the viewer. rigkit reads FBX through ufbx, which is C, and the WebAssembly build has
// no C toolchain, so the page does not read FBX itself: it sends a dropped or picked .fbx to the
// `rigkit view` server it was loaded from (`POST /convert/fbx`), which converts it to GLB exactly as
// `rigkit convert x.fbx x.glb` does, and opens that GLB. `rigkit view x.fbx` converts on the server
// at start-up and serves `x.fbx.glb`, so that path needs nothing here.

/// The GLB the `rigkit view` server makes of the FBX file `name`, named `name.glb`. Throws an Error
/// with rigkit's message (which names the file) when the server refuses it, or saying that a
/// server that does not convert (a static host, Vite's dev server) answered.
export async function fbxToGlb(name: string, bytes: Uint8Array): Promise<{ name: string; bytes: Uint8Array }> {
  let response: Response;
  try {
    response = await fetch(`/convert/fbx?name=${encodeURIComponent(name)}`, {
      method: 'POST',
      // Without this header the server refuses; a page of another site cannot send it.
      headers: { 'X-Rigkit-Convert': 'fbx', 'Content-Type': 'application/octet-stream' },
      body: bytes as BodyInit,
    });
  } catch (e) {
    throw new Error(`${name}: FBX is converted by the rigkit view server, which could not be reached (${e})`);
  }
  if (response.status === 422) throw new Error(await response.text());
  if (!response.ok) {
    throw new Error(`${name}: FBX is converted by the rigkit view server (run rigkit view); this server answered HTTP ${response.status}`);
  }
  return { name: `${name}.glb`, bytes: new Uint8Array(await response.arrayBuffer()) };
}
