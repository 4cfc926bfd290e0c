//! The state layout as data: what each state is, where each block starts, which states are
//! angles and which are outputs only. Everything else reads it instead of writing indices.

/// A contiguous run of states that one part of the model owns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// What the block holds.
    pub name: &'static str,
    /// Index of its first state.
    pub start: usize,
    /// Number of states.
    pub len: usize,
}

/// Where the blocks of each kind start: what the right-hand side reads, as constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    /// Body velocities (u, v, w) of the parachute and the payload.
    pub velocity: [usize; 2],
    /// Angular velocities (p, q) of the parachute, the riser and the payload.
    pub rates: [usize; 3],
    /// Attitude states of the parachute, the riser and the payload.
    pub attitude: [usize; 3],
    /// The parachute CG's position (x, y, z) in Earth axes.
    pub position: usize,
}

/// A model's state layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Every state's name, in order.
    pub names: &'static [&'static str],
    /// The blocks, in order, covering every state once.
    pub blocks: &'static [Block],
    /// Indices of the states that are angles, in radians.
    pub angles: &'static [usize],
    /// The motion depends on states `0..n_dynamic` only in still air or a wind that does
    /// not vary in space; the rest (the position) are then outputs, which integrate the
    /// motion and do not feed back. A wind that varies in space feeds the position back
    /// (`AirModel::varies_in_space`).
    pub n_dynamic: usize,
    /// Each body's pitch angle (its angle from the vertical for small roll), which the
    /// divergence and Euler-guard events watch: bodies 1 (parachute), 2 (riser), 3 (payload).
    pub pitch: [usize; 3],
    /// Where each kind of block starts.
    pub at: Blocks,
}

impl Layout {
    /// The number of states.
    pub const fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether it has no state.
    pub const fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The block called `name`.
    pub fn block(&self, name: &str) -> Option<Block> {
        self.blocks.iter().copied().find(|b| b.name == name)
    }

    /// The index of the state called `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|&n| n == name)
    }
}

/// Where the blocks of Wolf's model start: the parachute's (1) and the payload's (3) body
/// velocities, each body's angular velocity (p, q; no roll about the symmetry axis), each
/// body's Euler angles (ψ, θ, φ), and the parachute CG's position in Earth axes.
pub mod at {
    /// u1, v1, w1.
    pub const VELOCITY1: usize = 0;
    /// u3, v3, w3.
    pub const VELOCITY3: usize = 3;
    /// p1, q1.
    pub const RATES1: usize = 6;
    /// p2, q2 (the riser).
    pub const RATES2: usize = 8;
    /// p3, q3.
    pub const RATES3: usize = 10;
    /// ψj, θj, φj of body j = 1, 2, 3.
    pub const ATTITUDE: [usize; 3] = [12, 15, 18];
    /// x, y, z.
    pub const POSITION: usize = 21;
    /// Number of states.
    pub const N_STATES: usize = 24;
    /// a1x, a1y: the parachute's lagged crossflow, after Wolf's states (first-order lags).
    pub const LAG1: usize = 24;
    /// a3x, a3y: the payload's.
    pub const LAG3: usize = 26;
    /// Number of states with first-order lags.
    pub const N_LAGGED: usize = 28;
}

/// The layout of Wolf's model with Euler angles and a rigid riser.
pub const EULER_RIGID: Layout = Layout {
    names: &[
        "u1", "v1", "w1", "u3", "v3", "w3", "p1", "q1", "p2", "q2", "p3", "q3", "psi1", "th1",
        "phi1", "psi2", "th2", "phi2", "psi3", "th3", "phi3", "x", "y", "z",
    ],
    blocks: &EULER_RIGID_BLOCKS,
    angles: &{
        let mut angles = [0; 9];
        let mut i = 0;
        while i < 9 {
            angles[i] = at::ATTITUDE[i / 3] + i % 3;
            i += 1;
        }
        angles
    },
    n_dynamic: at::POSITION,
    pitch: [
        at::ATTITUDE[0] + 1,
        at::ATTITUDE[1] + 1,
        at::ATTITUDE[2] + 1,
    ],
    at: Blocks {
        velocity: [at::VELOCITY1, at::VELOCITY3],
        rates: [at::RATES1, at::RATES2, at::RATES3],
        attitude: at::ATTITUDE,
        position: at::POSITION,
    },
};

/// The blocks of Wolf's model, the position last.
const EULER_RIGID_BLOCKS: [Block; 9] = [
    Block {
        name: "velocity1",
        start: at::VELOCITY1,
        len: 3,
    },
    Block {
        name: "velocity3",
        start: at::VELOCITY3,
        len: 3,
    },
    Block {
        name: "rates1",
        start: at::RATES1,
        len: 2,
    },
    Block {
        name: "rates2",
        start: at::RATES2,
        len: 2,
    },
    Block {
        name: "rates3",
        start: at::RATES3,
        len: 2,
    },
    Block {
        name: "attitude1",
        start: at::ATTITUDE[0],
        len: 3,
    },
    Block {
        name: "attitude2",
        start: at::ATTITUDE[1],
        len: 3,
    },
    Block {
        name: "attitude3",
        start: at::ATTITUDE[2],
        len: 3,
    },
    Block {
        name: "position",
        start: at::POSITION,
        len: 3,
    },
];

/// The layout of Wolf's model with first-order lags (docs/theory.md §5.2): its 24 states,
/// then each body's lagged crossflow ξ = (a_jx, a_jy). The lag states come after the
/// position, so the first 24 mean what they mean in [`EULER_RIGID`]. They feed back, so
/// [`Layout::n_dynamic`] is every state and the Jacobian takes them all.
pub const EULER_RIGID_LAGGED: Layout = Layout {
    names: &[
        "u1", "v1", "w1", "u3", "v3", "w3", "p1", "q1", "p2", "q2", "p3", "q3", "psi1", "th1",
        "phi1", "psi2", "th2", "phi2", "psi3", "th3", "phi3", "x", "y", "z", "a1x", "a1y", "a3x",
        "a3y",
    ],
    blocks: &{
        let mut blocks = [EULER_RIGID_BLOCKS[0]; 11];
        let mut i = 0;
        while i < 9 {
            blocks[i] = EULER_RIGID_BLOCKS[i];
            i += 1;
        }
        blocks[9] = Block {
            name: "lag1",
            start: at::LAG1,
            len: 2,
        };
        blocks[10] = Block {
            name: "lag3",
            start: at::LAG3,
            len: 2,
        };
        blocks
    },
    n_dynamic: at::N_LAGGED,
    ..EULER_RIGID
};

/// Where the blocks of the quaternion layouts start ([`QUAT_RIGID`]): Wolf's velocities and
/// rates where they are in [`EULER_RIGID`], then each body's unit quaternion (w, x, y, z),
/// then the position.
pub mod qat {
    /// (w, x, y, z) of body j = 1, 2, 3.
    pub const ATTITUDE: [usize; 3] = [12, 16, 20];
    /// x, y, z.
    pub const POSITION: usize = 24;
    /// Number of states.
    pub const N_STATES: usize = 27;
    /// a1x, a1y: the parachute's lagged crossflow (first-order lags).
    pub const LAG1: usize = 27;
    /// a3x, a3y: the payload's.
    pub const LAG3: usize = 29;
    /// Number of states with first-order lags.
    pub const N_LAGGED: usize = 31;
}

/// The names of the quaternion layouts' first 27 states.
const QUAT_NAMES: [&str; qat::N_STATES] = [
    "u1", "v1", "w1", "u3", "v3", "w3", "p1", "q1", "p2", "q2", "p3", "q3", "qw1", "qx1", "qy1",
    "qz1", "qw2", "qx2", "qy2", "qz2", "qw3", "qx3", "qy3", "qz3", "x", "y", "z",
];

/// The blocks of the quaternion layout, the position last.
const QUAT_RIGID_BLOCKS: [Block; 9] = {
    let mut blocks = EULER_RIGID_BLOCKS;
    let mut j = 0;
    while j < 3 {
        blocks[5 + j] = Block {
            name: EULER_RIGID_BLOCKS[5 + j].name,
            start: qat::ATTITUDE[j],
            len: 4,
        };
        j += 1;
    }
    blocks[8] = Block {
        name: "position",
        start: qat::POSITION,
        len: 3,
    };
    blocks
};

/// The layout of Wolf's model with a unit quaternion per body (docs/theory.md §6) and a
/// rigid riser: 27 states. No state is an angle; each body's pitch and angle from the
/// vertical are derived from its quaternion (`attitude::Quaternion`), so [`Layout::pitch`]
/// holds each body's attitude block start.
pub const QUAT_RIGID: Layout = Layout {
    names: &QUAT_NAMES,
    blocks: &QUAT_RIGID_BLOCKS,
    angles: &[],
    n_dynamic: qat::POSITION,
    pitch: qat::ATTITUDE,
    at: Blocks {
        velocity: [at::VELOCITY1, at::VELOCITY3],
        rates: [at::RATES1, at::RATES2, at::RATES3],
        attitude: qat::ATTITUDE,
        position: qat::POSITION,
    },
};

/// [`QUAT_RIGID`] with first-order lags: its 27 states, then each body's lagged crossflow,
/// as [`EULER_RIGID_LAGGED`] follows [`EULER_RIGID`].
pub const QUAT_RIGID_LAGGED: Layout = Layout {
    names: &{
        let mut names = [""; qat::N_LAGGED];
        let mut i = 0;
        while i < qat::N_STATES {
            names[i] = QUAT_NAMES[i];
            i += 1;
        }
        let lags = ["a1x", "a1y", "a3x", "a3y"];
        while i < qat::N_LAGGED {
            names[i] = lags[i - qat::N_STATES];
            i += 1;
        }
        names
    },
    blocks: &{
        let mut blocks = [QUAT_RIGID_BLOCKS[0]; 11];
        let mut i = 0;
        while i < 9 {
            blocks[i] = QUAT_RIGID_BLOCKS[i];
            i += 1;
        }
        blocks[9] = Block {
            name: "lag1",
            start: qat::LAG1,
            len: 2,
        };
        blocks[10] = Block {
            name: "lag3",
            start: qat::LAG3,
            len: 2,
        };
        blocks
    },
    n_dynamic: qat::N_LAGGED,
    ..QUAT_RIGID
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blocks_cover_every_state_once_and_name_it() {
        let l = EULER_RIGID;
        assert_eq!(l.len(), at::N_STATES);
        let mut next = 0;
        for b in l.blocks {
            assert_eq!(b.start, next, "{}", b.name);
            next += b.len;
        }
        assert_eq!(next, l.len());
        assert_eq!(l.index("th3"), Some(l.pitch[2]));
        assert_eq!(l.index("x"), Some(l.n_dynamic));
        for &k in l.angles {
            let name = l.names[k];
            assert!(
                ["psi", "th", "phi"].iter().any(|p| name.starts_with(p)),
                "{name}"
            );
        }
        assert_eq!(l.block("attitude2").map(|b| b.start), l.index("psi2"));
    }

    #[test]
    fn the_lagged_layout_is_wolfs_then_the_lags() {
        let l = EULER_RIGID_LAGGED;
        assert_eq!(l.len(), at::N_LAGGED);
        assert_eq!(&l.names[..at::N_STATES], EULER_RIGID.names);
        let mut next = 0;
        for b in l.blocks {
            assert_eq!(b.start, next, "{}", b.name);
            next += b.len;
        }
        assert_eq!(next, l.len());
        assert_eq!(l.block("lag3").map(|b| b.start), l.index("a3x"));
        assert_eq!(
            (l.pitch, l.at, l.angles),
            (EULER_RIGID.pitch, EULER_RIGID.at, EULER_RIGID.angles)
        );
    }

    #[test]
    fn the_quaternion_layouts_cover_every_state_once() {
        for (l, n) in [
            (QUAT_RIGID, qat::N_STATES),
            (QUAT_RIGID_LAGGED, qat::N_LAGGED),
        ] {
            assert_eq!(l.len(), n);
            let mut next = 0;
            for b in l.blocks {
                assert_eq!(b.start, next, "{}", b.name);
                next += b.len;
            }
            assert_eq!(next, n);
            assert_eq!(l.block("attitude3").map(|b| b.start), l.index("qw3"));
            assert_eq!(l.index("x"), Some(l.at.position));
            // Wolf's velocities and rates are where the Euler layout has them.
            assert_eq!(&l.names[..12], &EULER_RIGID.names[..12]);
        }
        assert_eq!(
            QUAT_RIGID_LAGGED.block("lag1").map(|b| b.start),
            Some(qat::LAG1)
        );
        assert_eq!(
            &QUAT_RIGID_LAGGED.names[qat::N_STATES..],
            &EULER_RIGID_LAGGED.names[at::N_STATES..]
        );
    }
}
