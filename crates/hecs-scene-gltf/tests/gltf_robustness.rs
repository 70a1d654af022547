//! No file makes the importer panic: every shipped asset cut at many
//! lengths, with bits flipped and digits changed, must give `Ok` or `Err`.
//! `catch_unwind` is only here, to name the input that panicked; the
//! library itself never relies on it.

mod support;

use hecs_scene_animation::{ClipLibrary, SampleScratch, advance_players, sample_animations};
use hecs_scene_gltf::{ImportOptions, import_slice};
use hecs_scene_graph::{TransformCache, propagate_transforms};
use std::panic::{AssertUnwindSafe, catch_unwind};
use support::*;

/// xorshift64*: a fixed, seedable sequence.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[derive(Default)]
struct Tally {
    ok: usize,
    err: usize,
    panics: Vec<String>,
}

impl Tally {
    /// Imports `bytes`; when that works, plays every clip for a few frames
    /// (sampling a built clip must not fail either).
    fn run(&mut self, label: &str, bytes: &[u8]) {
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut world = hecs::World::new();
            let mut library = ClipLibrary::new();
            let imported = import_slice(
                bytes,
                None,
                label,
                &mut world,
                &mut library,
                &ImportOptions::default(),
            );
            if let Ok(scene) = &imported {
                for i in 0..scene.clips.len() {
                    let player = world.spawn(());
                    let _ = scene.play(&mut world, &library, player, i);
                }
                let mut scratch = SampleScratch::new();
                let mut cache = TransformCache::new();
                for _ in 0..3 {
                    advance_players(&mut world, &library, 0.37, &mut Vec::new());
                    sample_animations(&mut world, &library, &mut scratch);
                    propagate_transforms(&mut world, &mut cache);
                }
            }
            imported.is_ok()
        }));
        match result {
            Ok(true) => self.ok += 1,
            Ok(false) => self.err += 1,
            Err(payload) => {
                let message = payload
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                self.panics.push(format!("{label}: {message}"));
            }
        }
    }

    fn assert_no_panics(&self, what: &str) {
        assert!(
            self.panics.is_empty(),
            "{what}: {} panics ({} ok, {} errors):\n{}",
            self.panics.len(),
            self.ok,
            self.err,
            self.panics.join("\n")
        );
    }
}

/// Cut lengths: every one of the first 64 bytes, every one around each
/// 4-byte boundary of the first chunk headers, then `spread` lengths across
/// the file.
fn cut_lengths(len: usize, spread: usize) -> Vec<usize> {
    let mut lengths: Vec<usize> = (0..len.min(64)).collect();
    lengths.extend((1..spread).map(|i| i * len / spread));
    lengths.push(len - 1);
    lengths.sort_unstable();
    lengths.dedup();
    lengths
}

fn assets() -> Vec<(&'static str, Vec<u8>)> {
    ["Fox.glb", "BoxAnimated.gltf", "AnimatedTriangle.gltf"]
        .into_iter()
        .map(|name| (name, std::fs::read(asset(name)).unwrap()))
        .collect()
}

#[test]
fn truncated_assets_never_panic() {
    for (name, bytes) in assets() {
        let mut tally = Tally::default();
        for len in cut_lengths(bytes.len(), 400) {
            tally.run(&format!("{name} cut to {len}"), &bytes[..len]);
            if bytes.starts_with(b"glTF") && len >= 12 {
                // With the header's length patched, the cut lands inside a chunk.
                let mut cut = bytes[..len].to_vec();
                cut[8..12].copy_from_slice(&(len as u32).to_le_bytes());
                tally.run(&format!("{name} cut to {len}, length patched"), &cut);
            }
        }
        tally.assert_no_panics(name);
        assert!(tally.err > 0);
    }
}

#[test]
fn bit_flipped_assets_never_panic() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (name, bytes) in assets() {
        let mut tally = Tally::default();
        // The header and chunk headers bit by bit, then random bits anywhere.
        let mut positions: Vec<usize> = (0..bytes.len().min(28)).collect();
        positions.extend((0..600).map(|_| rng.below(bytes.len())));
        for &at in &positions {
            for bit in [rng.below(8), rng.below(8)] {
                let mut flipped = bytes.clone();
                flipped[at] ^= 1 << bit;
                tally.run(&format!("{name} byte {at} bit {bit}"), &flipped);
            }
        }
        // Several flips at once.
        for round in 0..200 {
            let mut flipped = bytes.clone();
            for _ in 0..8 {
                let at = rng.below(bytes.len());
                flipped[at] ^= 1 << rng.below(8);
            }
            tally.run(&format!("{name} round {round} of 8 flips"), &flipped);
        }
        tally.assert_no_panics(name);
        assert!(
            tally.ok > 0 && tally.err > 0,
            "{name}: {} ok, {} errors",
            tally.ok,
            tally.err
        );
    }
}

#[test]
fn changed_json_numbers_never_panic() {
    // Digits are where counts, offsets, lengths and indices live: changing
    // them reaches the accessor and hierarchy checks, not just the parser.
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    for (name, bytes) in assets() {
        let (json_start, json_end) = if bytes.starts_with(b"glTF") {
            let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
            (20, 20 + len)
        } else {
            (0, bytes.len())
        };
        let digits: Vec<usize> = (json_start..json_end)
            .filter(|&i| bytes[i].is_ascii_digit())
            .collect();
        let mut tally = Tally::default();
        for _ in 0..700 {
            let at = digits[rng.below(digits.len())];
            let mut changed = bytes.clone();
            changed[at] = b"0123456789-"[rng.below(11)];
            tally.run(
                &format!("{name} byte {at} = {:?}", changed[at] as char),
                &changed,
            );
        }
        tally.assert_no_panics(name);
        assert!(
            tally.ok > 0 && tally.err > 0,
            "{name}: {} ok, {} errors",
            tally.ok,
            tally.err
        );
    }
}
