use crate::clip::Clip;
use slotmap::SlotMap;

slotmap::new_key_type! {
    /// A stable handle to a clip in a [`ClipLibrary`]. A removed clip's id
    /// never names another clip.
    pub struct ClipId;
}

/// The arena of clips shared by every player: a clip played by 4,000 rigs
/// is stored once.
///
/// Removing a clip is allowed at any time: players that still play it stop
/// playing that state and [`sample_animations`](crate::sample_animations)
/// reports [`SampleEvent::ClipRemoved`](crate::SampleEvent::ClipRemoved);
/// nothing reads a removed clip.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, Default)]
pub struct ClipLibrary {
    clips: SlotMap<ClipId, Clip>,
}

impl ClipLibrary {
    /// An empty library.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores a clip and returns its id.
    pub fn add(&mut self, clip: Clip) -> ClipId {
        self.clips.insert(clip)
    }

    /// The clip with this id.
    #[must_use]
    pub fn get(&self, id: ClipId) -> Option<&Clip> {
        self.clips.get(id)
    }

    /// Removes a clip, returning it.
    pub fn remove(&mut self, id: ClipId) -> Option<Clip> {
        self.clips.remove(id)
    }

    /// The id of the first clip with this name.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<ClipId> {
        self.clips
            .iter()
            .find(|(_, c)| c.name() == name)
            .map(|(id, _)| id)
    }

    /// Every clip with its id.
    pub fn iter(&self) -> impl Iterator<Item = (ClipId, &Clip)> {
        self.clips.iter()
    }

    /// Number of clips.
    #[must_use]
    pub fn len(&self) -> usize {
        self.clips.len()
    }

    /// Whether the library is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.clips.is_empty()
    }
}
