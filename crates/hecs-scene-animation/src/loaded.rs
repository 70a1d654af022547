//! A clip that a loader added to the library, with what it drives and how
//! to play it: the one type both the scene-file loader and the glTF
//! importer return.

use crate::{ApplyMode, BindError, Binding, ClipId, ClipLibrary, StateId, bind_clip};
use hecs::{Entity, World};

/// A clip a loader added to a [`ClipLibrary`], with the mode its file asks
/// for and the node each of its tracks drives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoadedClip {
    /// The clip in the library.
    pub id: ClipId,
    /// Its name.
    pub name: String,
    /// The mode the file asks it to be played in (scene files say;
    /// glTF is always [`ApplyMode::Absolute`]).
    pub mode: ApplyMode,
    /// The node entity of each track, in track order.
    pub targets: Vec<Entity>,
    /// The file's index of each track's node, in track order (the node's
    /// place in a scene file's `nodes`, or its glTF node index).
    pub target_nodes: Vec<usize>,
}

impl LoadedClip {
    /// The binding that puts each track on its loaded node.
    #[must_use]
    pub fn binding(&self) -> Binding {
        Binding::Entities(self.targets.clone())
    }

    /// Binds the clip to the player entity `player` on its loaded nodes, in
    /// its mode (see [`bind_clip`]); the state starts enabled and looping,
    /// at time 0.
    ///
    /// # Errors
    ///
    /// As [`bind_clip`]: for example [`BindError::AlreadyAnimated`] when
    /// another player drives one of the nodes, [`BindError::NotANode`] when
    /// a node was despawned, [`BindError::UnknownClip`] when the clip was
    /// removed from the library.
    pub fn play(
        &self,
        world: &mut World,
        library: &ClipLibrary,
        player: Entity,
    ) -> Result<StateId, BindError> {
        bind_clip(world, player, library, self.id, &self.binding(), self.mode)
    }

    /// The clip at `index` of `clips`, or the error that names the index.
    ///
    /// # Errors
    ///
    /// [`BindError::NoSuchClipIndex`] for an index past the end.
    pub fn at(clips: &[Self], index: usize) -> Result<&Self, BindError> {
        clips.get(index).ok_or(BindError::NoSuchClipIndex {
            index,
            clips: clips.len(),
        })
    }

    /// The index of the clip named `name_or_index`, or else, if it is a
    /// number below the clip count, that index (a name wins: a clip may be
    /// called `"1"`).
    #[must_use]
    pub fn find(clips: &[Self], name_or_index: &str) -> Option<usize> {
        clips
            .iter()
            .position(|c| c.name == name_or_index)
            .or_else(|| {
                name_or_index
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < clips.len())
            })
    }
}
