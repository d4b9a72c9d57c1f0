//! A flexible tower between the platform and the nacelle: the [`FlexibleChain`] of the tower,
//! its base carried by the platform and its top carrying the rest of the turbine. It is part of
//! [`crate::RigidTurbine`] (setting `tower`), whose coordinates it extends; everything above the
//! tower top (nacelle, drivetrain, rotor) rides on the tower-top frame.
//!
//! ## Frames
//! Platform frame: the tower base sits at `(0, 0, TowerBsHt)` with the platform's orientation;
//! the tower's member frame is x fore-aft (downwind), y side-to-side, z up. The tower top frame
//! is the chain's tip frame. The turbine above it is computed with the *carried base*: the
//! tower-top frame carried down by the tower-top height along its own z axis, i.e. the frame
//! that coincides with the platform frame when the tower is undeflected, so the turbine's
//! geometry stays given from the platform reference point.
//!
//! ## Channels (ElastoDyn names and units)
//! `TwrBsFxt`..`TwrBsFzt` (kN), `TwrBsMxt`..`TwrBsMzt` (kN-m): the tower's load on the platform at
//! the tower base, platform frame; `TTDspFA`, `TTDspSS`, `TTDspAx` (m): tower-top translation
//! relative to the undeflected top, platform frame; `TTDspRoll`, `TTDspPtch`, `TTDspTwst` (deg):
//! tower-top rotation relative to the platform (Euler x-y-z angles); `YawBrMxp`..`YawBrMzp`
//! (kN-m): the moment the nacelle applies to the tower top, in the tower-top frame; `NacYaw`
//! (deg): the yaw bearing's angle (0 when the bearing is rigid, no yaw DOF).

use fwt_core::rigid::{self, Loads, RigidMotion};
use fwt_core::{ChannelSpec, VariableSpec};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};

use crate::StructError;
use crate::flexible_blade::chain_coordinates;
use crate::flexible_chain::{ChainKinematics, FlexibleChain, NodeLoad};

/// The flexible tower model of a turbine.
#[derive(Clone, Debug, PartialEq)]
pub struct FlexibleTower {
    pub chain: FlexibleChain,
    /// Height of the tower base above the platform reference point (TowerBsHt, m).
    pub base_height: f64,
    /// Tower length TowerHt - TowerBsHt (m).
    pub length: f64,
}

/// One evaluation of the tower: the load it applies to the platform (about the platform
/// reference point) and its base and top frames.
pub(crate) struct TowerPass {
    pub on_platform: Loads,
    /// What the turbine above applies at the top (earth frame, about the top point).
    pub top_load: Loads,
    pub root: RigidMotion,
    pub top: RigidMotion,
}

/// The tower's frames at a state (see [`FlexibleTower::kinematics`]).
pub(crate) struct TowerKinematics {
    pub carried_base: RigidMotion,
    pub root: RigidMotion,
    pub top: RigidMotion,
    pub chain: ChainKinematics,
}

/// A frame rigidly attached to `f` at `offset` (in `f`'s axes).
pub(crate) fn attached(f: &RigidMotion, offset: &Vector3<f64>) -> RigidMotion {
    let d = f.orientation * offset;
    let (w, a) = (f.angular_velocity, f.angular_acceleration);
    RigidMotion {
        position: f.position + d,
        orientation: f.orientation,
        velocity: f.velocity + w.cross(&d),
        angular_velocity: w,
        acceleration: f.acceleration + a.cross(&d) + w.cross(&w.cross(&d)),
        angular_acceleration: a,
    }
}

impl FlexibleTower {
    /// Checks the figures.
    pub fn new(chain: FlexibleChain, base_height: f64, length: f64) -> Result<Self, StructError> {
        if !(base_height.is_finite() && length.is_finite() && length > 0.0) {
            return Err(StructError::invalid(
                "tower",
                format!(
                    "base height {base_height} m and length {length} m must be finite, length > 0"
                ),
            ));
        }
        Ok(FlexibleTower {
            chain,
            base_height,
            length,
        })
    }

    /// Height of the tower top above the platform reference point (m).
    pub fn top_height(&self) -> f64 {
        self.base_height + self.length
    }

    pub(crate) fn coordinates(&self) -> Vec<VariableSpec> {
        chain_coordinates("tower", &self.chain)
    }

    pub(crate) fn channels() -> Vec<ChannelSpec> {
        let mut channels = Vec::new();
        for (what, unit) in [("TwrBsF", "kN"), ("TwrBsM", "kN-m")] {
            for axis in ["x", "y", "z"] {
                channels.push(ChannelSpec::new(format!("{what}{axis}t"), unit));
            }
        }
        for n in ["TTDspFA", "TTDspSS", "TTDspAx"] {
            channels.push(ChannelSpec::new(n, "m"));
        }
        for n in ["TTDspRoll", "TTDspPtch", "TTDspTwst"] {
            channels.push(ChannelSpec::new(n, "deg"));
        }
        for n in ["YawBrMxp", "YawBrMyp", "YawBrMzp"] {
            channels.push(ChannelSpec::new(n, "kN-m"));
        }
        channels.push(ChannelSpec::new("NacYaw", "deg"));
        channels
    }

    /// The tower's kinematics for the platform motion and the tower coordinates: the carried
    /// base (see the module documentation), the base and top frames and the chain's frames.
    pub(crate) fn kinematics(
        &self,
        platform: &RigidMotion,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> TowerKinematics {
        let root = attached(platform, &Vector3::new(0.0, 0.0, self.base_height));
        let chain = self.chain.kinematics(&root, q, qd, qdd);
        let top = RigidMotion {
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                *chain.rotations.last().expect("a chain has a tip"),
            )),
            ..*chain.frames.last().expect("a chain has a tip")
        };
        let carried_base = attached(&top, &Vector3::new(0.0, 0.0, -self.top_height()));
        TowerKinematics {
            carried_base,
            root,
            top,
            chain,
        }
    }

    /// The tower's residual into `r` at the state of `kin`, with `top_load` (what the turbine
    /// above applies at the tower top, earth frame, about the top point) and gravity `g`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pass(
        &self,
        platform: &RigidMotion,
        kin: TowerKinematics,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        top_load: &Loads,
        gravity: &Vector3<f64>,
        r: &mut [f64],
    ) -> TowerPass {
        let last = self.chain.links.len() - 1;
        let load = NodeLoad {
            link: last,
            node: self.chain.links[last].node_rest.len() - 1,
            loads: *top_load,
        };
        let reaction =
            self.chain
                .residual_with_kinematics(&kin.chain, q, qd, qdd, gravity, &[load], r);
        let on_platform = Loads {
            force: -reaction.force,
            moment: -reaction.moment,
        }
        .shifted(&kin.root.position, &platform.position);
        TowerPass {
            on_platform,
            top_load: *top_load,
            root: kin.root,
            top: kin.top,
        }
    }

    /// Channel values (see the module documentation) into `v`; `yaw` the bearing's angle (rad).
    pub(crate) fn write_channels(
        &self,
        platform: &RigidMotion,
        pass: &TowerPass,
        yaw: f64,
        v: &mut [f64],
    ) {
        let rp = platform.orientation.to_rotation_matrix().into_inner();
        let undeflected = pass.root.position + rp * Vector3::new(0.0, 0.0, self.length);
        let d = rp.transpose() * (pass.top.position - undeflected);
        let rt = pass.top.orientation.to_rotation_matrix().into_inner();
        let turn = rigid::euler_xyz_from_rotation(&(rp.transpose() * rt));
        let at_base = pass
            .on_platform
            .shifted(&platform.position, &pass.root.position);
        let f = rp.transpose() * at_base.force;
        let m = rp.transpose() * at_base.moment;
        let yaw_bearing = rt.transpose() * pass.top_load.moment;
        for i in 0..3 {
            v[i] = f[i] / 1000.0;
            v[3 + i] = m[i] / 1000.0;
            v[6 + i] = d[i];
            v[9 + i] = turn[i].to_degrees();
            v[12 + i] = yaw_bearing[i] / 1000.0;
        }
        v[15] = yaw.to_degrees();
    }
}
