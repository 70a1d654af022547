//! `Serialize` / `Deserialize` for the animation types whose fields are not
//! plain data (the `serde` feature; docs/GUIDE.md, "Saving a world with
//! serde"). The plain ones derive theirs where they are defined.
//!
//! What is saved is what cannot be derived; what is derived is rebuilt on
//! load, through the same code that builds it in the first place:
//!
//! - a [`Clip`] is written as its [`RawClip`] and read back through
//!   [`Clip::new`], which checks it (every error of a hand-built clip) and
//!   rebuilds the spline tangents; rotations saved unit stay as they were,
//!   bit for bit;
//! - an [`AnimationPlayer`] is written without its union of targets, slots
//!   and key cursors, and read back through its reindexing (fresh slots,
//!   a fresh revision, cursors at the first key);
//! - a [`Playback`] is read back only if its time lies in its clip.

use crate::player::{ClipState, Fade};
use crate::{AnimationPlayer, BlendMode, Clip, LoopMode, Playback, RawClip};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

impl Serialize for Clip {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.to_raw().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Clip {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Self::new(RawClip::deserialize(deserializer)?).map_err(D::Error::custom)
    }
}

/// What a saved [`AnimationPlayer`] holds (borrowed to write it).
#[derive(Serialize)]
struct PlayerRef<'a> {
    states: &'a [ClipState],
    blend: BlendMode,
    next_id: u32,
    next_stamp: u64,
    fades: &'a [Fade],
}

/// What a saved [`AnimationPlayer`] holds (owned to read it).
#[derive(Deserialize)]
struct PlayerData {
    states: Vec<ClipState>,
    blend: BlendMode,
    next_id: u32,
    next_stamp: u64,
    fades: Vec<Fade>,
}

impl Serialize for AnimationPlayer {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        PlayerRef {
            states: &self.states,
            blend: self.blend,
            next_id: self.next_id,
            next_stamp: self.next_stamp,
            fades: &self.fades,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for AnimationPlayer {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = PlayerData::deserialize(deserializer)?;
        let mut player = Self {
            states: d.states,
            blend: d.blend,
            next_id: d.next_id,
            next_stamp: d.next_stamp,
            fades: d.fades,
            ..Self::default()
        };
        for s in &mut player.states {
            s.cursors = vec![[0; 3]; s.targets.len()];
            // A hand-edited counter must not hand out a state's id or an
            // enable stamp again (the stamps order the Relative blend).
            player.next_id = player.next_id.max(s.id.0.saturating_add(1));
            player.next_stamp = player.next_stamp.max(s.enable_stamp.saturating_add(1));
        }
        if player.next_id == u32::MAX || player.next_stamp == u64::MAX {
            return Err(D::Error::custom(format!(
                "player counters exhausted (next state id {}, next enable stamp {}): no room for another state",
                player.next_id, player.next_stamp
            )));
        }
        player.reindex();
        Ok(player)
    }
}

/// A saved [`Playback`], checked before it is accepted.
#[derive(Deserialize)]
pub(crate) struct PlaybackData {
    time: f32,
    phase: f32,
    length: f32,
    loop_mode: LoopMode,
    weight: f32,
    speed: f32,
}

impl TryFrom<PlaybackData> for Playback {
    type Error = String;

    fn try_from(d: PlaybackData) -> Result<Self, String> {
        let length_ok = d.length.is_finite() && d.length >= 0.0;
        let time_ok = (0.0..=d.length).contains(&d.time);
        let phase_ok = (0.0..=2.0 * d.length).contains(&d.phase);
        if !(length_ok && time_ok && phase_ok) {
            return Err(format!(
                "playback time {} (phase {}) outside its clip of length {}",
                d.time, d.phase, d.length
            ));
        }
        let mut p = Self::new(d.length);
        (p.time, p.phase) = (d.time, d.phase);
        (p.loop_mode, p.weight, p.speed) = (d.loop_mode, d.weight, d.speed);
        Ok(p)
    }
}
