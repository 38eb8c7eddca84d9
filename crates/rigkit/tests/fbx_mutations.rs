//! A mutation fuzzer for the FBX loader that needs no sanitizer build (cargo fuzz's ASan build of
//! ufbx takes long on a loaded host): the shared FBX files with random byte flips, insertions,
//! deletions, truncations and splices, each given to `fbx::parse`, which must return, not panic
//! or crash. Ignored by default; run for a time with
//!   RIGKIT_FBX_MUTATE_SECS=600 nice -n 15 cargo test --release -p rigkit --test fbx_mutations -- --ignored --nocapture
//! It prints the number of inputs tried. Deterministic per seed (RIGKIT_FBX_MUTATE_SEED).

mod common;

use rigkit::io::fbx::{self, FbxOptions};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut v = seeds[rng.below(seeds.len())].clone();
    for _ in 0..1 + rng.below(8) {
        if v.is_empty() {
            break;
        }
        let at = rng.below(v.len());
        match rng.below(7) {
            0 => v[at] ^= 1 << rng.below(8),
            1 => v[at] = rng.next() as u8,
            2 => v.truncate(at),
            3 => {
                let n = rng.below(64).min(v.len() - at);
                v.drain(at..at + n);
            }
            4 => {
                let b = rng.next().to_le_bytes();
                v.splice(at..at, b[..1 + rng.below(8)].iter().copied());
            }
            5 => {
                // Overwrite 4 bytes with an interesting 32-bit value (lengths, counts, offsets).
                let vals = [
                    0u32,
                    1,
                    0x7fff_ffff,
                    0xffff_ffff,
                    0x8000_0000,
                    0x100,
                    0xffff,
                ];
                let x = vals[rng.below(vals.len())].to_le_bytes();
                for (i, b) in x.iter().enumerate() {
                    if let Some(slot) = v.get_mut(at + i) {
                        *slot = *b;
                    }
                }
            }
            _ => {
                let other = &seeds[rng.below(seeds.len())];
                let from = rng.below(other.len());
                let n = rng.below(4096).min(other.len() - from);
                v.splice(at..at, other[from..from + n].iter().copied());
            }
        }
    }
    v
}

#[test]
#[ignore]
fn mutated_fbx_files_never_panic() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: shared data missing");
        return;
    };
    let secs: u64 = std::env::var("RIGKIT_FBX_MUTATE_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let seed: u64 = std::env::var("RIGKIT_FBX_MUTATE_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed);
    let mut seeds = Vec::new();
    for e in std::fs::read_dir(dir.join("fbx")).unwrap() {
        seeds.push(std::fs::read(e.unwrap().path()).unwrap());
    }
    let mut rng = Rng(seed | 1);
    let start = std::time::Instant::now();
    let (mut tried, mut loaded) = (0u64, 0u64);
    while start.elapsed().as_secs() < secs {
        let input = mutate(&mut rng, &seeds);
        if fbx::parse("mutated.fbx", &input, &FbxOptions::default()).is_ok() {
            loaded += 1;
        }
        tried += 1;
    }
    println!(
        "{tried} mutated inputs in {:.0} s ({loaded} loaded, {} refused with an error), no panic",
        start.elapsed().as_secs_f64(),
        tried - loaded
    );
}
