//! Load time of a real Collada file (gz_walk_human.dae: 2.3 MB, 7845 positions, 31 matrix
//! animations) with rigkit's importer, against an anchor measured in the same run: the floor any
//! importer pays, roxmltree parsing the same text and converting every number of every array,
//! `<p>`, `<vcount>` and `<v>` (no scene, skin, de-indexing or animation work).
//!
//! `cargo bench -p rigkit-bench --bench collada_load` (set RIGKIT_DATA if the data is not in ../shared/data).

use rigkit_bench::data as common;

use rigkit_bench::timer::median;

use criterion::{black_box, Criterion};

/// The anchor: parse the XML and every number in it.
fn parse_numbers(text: &str) -> usize {
    let doc = roxmltree::Document::parse(text).expect("anchor parse");
    let mut n = 0;
    for node in doc.descendants() {
        let tag = node.tag_name().name();
        if tag == "float_array" {
            let v: Vec<f32> = node
                .text()
                .unwrap_or("")
                .split_ascii_whitespace()
                .map(|t| t.parse().unwrap_or(0.0))
                .collect();
            n += v.len();
        } else if matches!(tag, "p" | "vcount" | "v") {
            let v: Vec<i64> = node
                .text()
                .unwrap_or("")
                .split_ascii_whitespace()
                .map(|t| t.parse().unwrap_or(0))
                .collect();
            n += v.len();
        }
    }
    n
}

fn main() {
    let Some(path) = common::data_file("collada/gz_walk_human.dae") else {
        eprintln!("SKIP: gz_walk_human.dae not found (set RIGKIT_DATA)");
        return;
    };
    let text = std::fs::read_to_string(&path).expect("read");
    let mut ours = || {
        black_box(rigkit::io::collada::parse("gz_walk_human.dae", &text, "walk").expect("load"));
    };
    let mut anchor = || {
        black_box(parse_numbers(&text));
    };
    ours();
    anchor();
    let (a, b) = (median(&mut ours, 21), median(&mut anchor, 21));
    println!(
        "gz_walk_human.dae ({} bytes): rigkit collada::parse median {:.2} ms; roxmltree parse + all numbers {:.2} ms; \
         ratio rigkit/anchor {:.2}",
        text.len(),
        a.as_secs_f64() * 1e3,
        b.as_secs_f64() * 1e3,
        a.as_secs_f64() / b.as_secs_f64()
    );
    let mut c = Criterion::default().sample_size(20).configure_from_args();
    c.bench_function("collada_load/rigkit gz_walk_human", |bch| {
        bch.iter(&mut ours)
    });
    c.bench_function(
        "collada_load/roxmltree+numbers anchor gz_walk_human",
        |bch| bch.iter(&mut anchor),
    );
    c.final_summary();
}
