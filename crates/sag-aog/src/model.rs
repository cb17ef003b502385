//! The fitted terms of one atomic action and one joint sub-task, their
//! attributes, and the sufficient statistics they are refitted from.

use sag_dist::{
    DistError, Gaussian2, Gaussian2Stats, LogNormal, LogNormalStats, Spherical3, Spherical3Stats,
    SphericalPoint, SufficientStats, VonMises, VonMisesProduct, VonMisesProductStats,
    VonMisesStats,
};
use serde::{Deserialize, Serialize};

use crate::features::{
    ActionFeatures, LimbFeatures, PreparedAction, PreparedLimb, PreparedSubtask, SubtaskFeatures,
};

/// Motion attribute of a limb in an atomic action (Sec. IV, VI-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Motion {
    /// The hand moves (mean hand movement at least the threshold).
    Moving,
    /// The hand stays put.
    Static,
}

/// What a relation attribute links agent 2's hand to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Target {
    /// Agent 1's hand: 0 left, 1 right.
    Hand(usize),
    /// The object.
    Object,
}

/// Relation attribute kind (Sec. IV, VI-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Relation {
    /// The hand ends near the target.
    Approaching,
    /// The hand is near the target and stays there.
    Holding,
}

impl Motion {
    /// `moving` or `static`.
    pub fn word(self) -> &'static str {
        match self {
            Motion::Moving => "moving",
            Motion::Static => "static",
        }
    }
}

impl Relation {
    /// `approaching` or `holding`.
    pub fn word(self) -> &'static str {
        match self {
            Relation::Approaching => "approaching",
            Relation::Holding => "holding",
        }
    }
}

/// `left` or `right` for a hand index.
pub fn hand_word(l: usize) -> &'static str {
    if l == 0 { "left" } else { "right" }
}

impl RelationAttr {
    /// In words: `holding: agent 2's right hand - agent 1's right hand`.
    pub fn describe(&self) -> String {
        let target = match self.target {
            Target::Hand(l) => format!("agent 1's {} hand", hand_word(l)),
            Target::Object => "the object".to_owned(),
        };
        format!(
            "{}: agent 2's {} hand - {target}",
            self.relation.word(),
            hand_word(self.hand)
        )
    }
}

/// A relation attribute bundled with a joint sub-task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RelationAttr {
    /// Agent 2's hand: 0 left, 1 right.
    pub hand: usize,
    /// What it relates to.
    pub target: Target,
    /// Approaching or holding.
    pub relation: Relation,
    /// Mean final distance, metres.
    pub mean_distance: f64,
    /// Mean change of the distance vector, metres.
    pub mean_change: f64,
}

/// Eq. 2 for one limb.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LimbModel {
    /// psi_o of the angle change.
    pub angle_change: VonMisesProduct<4>,
    /// psi_o of the final angles.
    pub final_angles: VonMisesProduct<4>,
    /// psi_3v of the hand movement.
    pub hand_move: Spherical3,
    /// psi_3v of the final hand position.
    pub final_hand: Spherical3,
}

impl LimbModel {
    /// ln of eq. 2.
    pub fn ln_likelihood(&self, f: &LimbFeatures) -> f64 {
        self.ln_likelihood_prepared(&f.prepare())
    }

    /// Entropy of eq. 2's terms, nats: `-E[ln_likelihood]` for features
    /// drawn from the terms themselves.
    pub fn entropy(&self) -> f64 {
        self.angle_change.entropy()
            + self.final_angles.entropy()
            + self.hand_move.entropy()
            + self.final_hand.entropy()
    }

    /// The same terms with every concentration and shape capped at `lim`
    /// (see [`FitLimits`]), which only widens them.
    pub fn widened(&self, lim: &FitLimits) -> Result<Self, DistError> {
        Ok(LimbModel {
            angle_change: cap_product(self.angle_change, lim)?,
            final_angles: cap_product(self.final_angles, lim)?,
            hand_move: cap_sph(self.hand_move, lim)?,
            final_hand: cap_sph(self.final_hand, lim)?,
        })
    }

    /// ln of eq. 2 for prepared features.
    pub fn ln_likelihood_prepared(&self, f: &PreparedLimb) -> f64 {
        self.angle_change.ln_pdf_units(&f.angle_change)
            + self.final_angles.ln_pdf_units(&f.final_angles)
            + self.hand_move.ln_pdf_point(&f.hand_move)
            + self.final_hand.ln_pdf_point(&f.final_hand)
    }
}

/// One atomic action of one agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionModel {
    /// `[left, right]` limb terms.
    pub limbs: [LimbModel; 2],
    /// Duration prior (eq. 8), frames.
    pub duration: LogNormal,
    /// Intervals the model was fitted on.
    pub count: usize,
    /// `[left, right]` motion attributes.
    pub motion: [Motion; 2],
}

impl ActionModel {
    /// ln of eq. 3 (both limbs), without the duration.
    pub fn ln_likelihood(&self, f: &ActionFeatures) -> f64 {
        self.ln_likelihood_prepared(&f.prepare())
    }

    /// Entropy of eq. 3's terms (both limbs), nats.
    pub fn entropy(&self) -> f64 {
        self.limbs[0].entropy() + self.limbs[1].entropy()
    }

    /// The same action with its limbs' terms capped at `lim` and its
    /// duration's sigma at least `lim.min_sigma` (see [`FitLimits`]).
    pub fn widened(&self, lim: &FitLimits) -> Result<Self, DistError> {
        Ok(ActionModel {
            limbs: [self.limbs[0].widened(lim)?, self.limbs[1].widened(lim)?],
            duration: cap_duration(self.duration, lim)?,
            ..self.clone()
        })
    }

    /// ln of eq. 3 for prepared features.
    pub fn ln_likelihood_prepared(&self, f: &PreparedAction) -> f64 {
        self.limbs[0].ln_likelihood_prepared(&f.limbs[0])
            + self.limbs[1].ln_likelihood_prepared(&f.limbs[1])
    }
}

/// One joint sub-task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubtaskModel {
    /// psi_o of the final facing.
    pub facing: VonMises,
    /// psi_2v of the final base position.
    pub base: Gaussian2,
    /// psi_3v of the final hand vectors `[l][l']`.
    pub final_distance: [[Spherical3; 2]; 2],
    /// psi_3v of their change.
    pub distance_change: [[Spherical3; 2]; 2],
    /// psi_3v of the object minus agent 2's hands, final and change, when the
    /// category has an object.
    pub object: Option<([Spherical3; 2], [Spherical3; 2])>,
    /// Duration prior, frames.
    pub duration: LogNormal,
    /// Intervals the model was fitted on.
    pub count: usize,
    /// Relation attributes.
    pub relations: Vec<RelationAttr>,
}

impl SubtaskModel {
    /// ln of eq. 6, without the duration. Object terms count where both the
    /// model and the interval have an object.
    pub fn ln_likelihood(&self, f: &SubtaskFeatures) -> f64 {
        self.ln_likelihood_prepared(&f.prepare())
    }

    /// The same sub-task with its relation terms' concentrations and shapes
    /// capped at `lim` and its duration's sigma at least `lim.min_sigma`
    /// (the base position's Gaussian is left as it is).
    pub fn widened(&self, lim: &FitLimits) -> Result<Self, DistError> {
        let pair = |a: &[Spherical3; 2]| -> Result<[Spherical3; 2], DistError> {
            Ok([cap_sph(a[0], lim)?, cap_sph(a[1], lim)?])
        };
        Ok(SubtaskModel {
            facing: cap_vm(self.facing, lim)?,
            final_distance: [
                pair(&self.final_distance[0])?,
                pair(&self.final_distance[1])?,
            ],
            distance_change: [
                pair(&self.distance_change[0])?,
                pair(&self.distance_change[1])?,
            ],
            object: match &self.object {
                Some((fin, chg)) => Some((pair(fin)?, pair(chg)?)),
                None => None,
            },
            duration: cap_duration(self.duration, lim)?,
            ..self.clone()
        })
    }

    /// ln of eq. 6 for prepared features.
    pub fn ln_likelihood_prepared(&self, f: &PreparedSubtask) -> f64 {
        let mut s = self.facing.ln_pdf_unit(&f.facing) + self.base.ln_pdf(f.features.base);
        for l in 0..2 {
            for lp in 0..2 {
                s += self.final_distance[l][lp].ln_pdf_point(&f.final_distance[l][lp]);
                s += self.distance_change[l][lp].ln_pdf_point(&f.distance_change[l][lp]);
            }
        }
        if let (Some((fin, chg)), Some((of, oc))) = (&self.object, &f.object) {
            for lp in 0..2 {
                s += fin[lp].ln_pdf_point(&of[lp]) + chg[lp].ln_pdf_point(&oc[lp]);
            }
        }
        s
    }
}

/// Limits applied when fitting from few intervals: concentrations and shapes
/// are capped (a label holding two nearly equal intervals would otherwise get
/// a near-infinite concentration and repel every other interval), and a
/// label with fewer than `min_count` intervals uses the pooled model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct FitLimits {
    /// Largest von Mises concentration (default 200: a circular sd of 4 deg).
    pub max_kappa: f64,
    /// Largest Weibull shape (default 30).
    pub max_shape: f64,
    /// Smallest log-normal sigma of a duration (default 0.1).
    pub min_sigma: f64,
    /// Fewer intervals than this: use the pooled model (default 2).
    pub min_count: usize,
}

impl Default for FitLimits {
    fn default() -> Self {
        FitLimits {
            max_kappa: 200.0,
            max_shape: 30.0,
            min_sigma: 0.1,
            min_count: 2,
        }
    }
}

fn cap_vm(v: VonMises, lim: &FitLimits) -> Result<VonMises, DistError> {
    if v.kappa() <= lim.max_kappa {
        return Ok(v);
    }
    VonMises::new(v.mu(), lim.max_kappa)
}

fn cap_product(p: VonMisesProduct<4>, lim: &FitLimits) -> Result<VonMisesProduct<4>, DistError> {
    let f = p.factors();
    Ok(VonMisesProduct::new([
        cap_vm(f[0], lim)?,
        cap_vm(f[1], lim)?,
        cap_vm(f[2], lim)?,
        cap_vm(f[3], lim)?,
    ]))
}

fn cap_sph(s: Spherical3, lim: &FitLimits) -> Result<Spherical3, DistError> {
    Ok(Spherical3 {
        radial: if s.radial.shape() <= lim.max_shape {
            s.radial
        } else {
            sag_dist::Weibull::new(lim.max_shape, s.radial.scale())?
        },
        polar: cap_vm(s.polar, lim)?,
        azimuth: cap_vm(s.azimuth, lim)?,
    })
}

fn cap_duration(d: LogNormal, lim: &FitLimits) -> Result<LogNormal, DistError> {
    LogNormal::new(d.mu(), d.sigma().max(lim.min_sigma))
}

/// `s.fit()`, or `s.fit_from(start)` when there is a start.
fn fit_near<T: ?Sized, S: SufficientStats<T>>(
    s: &mut S,
    start: Option<&S::Model>,
) -> Result<S::Model, DistError> {
    match start {
        Some(m) => s.fit_from(m),
        None => s.fit(),
    }
}

/// Statistics of one limb.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LimbStats {
    angle_change: VonMisesProductStats<4>,
    final_angles: VonMisesProductStats<4>,
    hand_move: Spherical3Stats,
    final_hand: Spherical3Stats,
}

impl LimbStats {
    fn add(&mut self, f: &PreparedLimb) -> Result<(), DistError> {
        self.angle_change.add_units(&f.angle_change)?;
        self.final_angles.add_units(&f.final_angles)?;
        self.hand_move.add_point(&f.hand_move)?;
        self.final_hand.add_point(&f.final_hand)
    }

    fn remove(&mut self, f: &PreparedLimb) -> Result<(), DistError> {
        self.angle_change.remove_units(&f.angle_change)?;
        self.final_angles.remove_units(&f.final_angles)?;
        self.hand_move.remove_point(&f.hand_move)?;
        self.final_hand.remove_point(&f.final_hand)
    }

    fn fit(&self, lim: &FitLimits) -> Result<LimbModel, DistError> {
        Ok(LimbModel {
            angle_change: cap_product(self.angle_change.fit()?, lim)?,
            final_angles: cap_product(self.final_angles.fit()?, lim)?,
            hand_move: cap_sph(self.hand_move.fit()?, lim)?,
            final_hand: cap_sph(self.final_hand.fit()?, lim)?,
        })
    }

    fn fit_from(&mut self, lim: &FitLimits, start: &LimbModel) -> Result<LimbModel, DistError> {
        Ok(LimbModel {
            angle_change: cap_product(self.angle_change.fit_from(&start.angle_change)?, lim)?,
            final_angles: cap_product(self.final_angles.fit_from(&start.final_angles)?, lim)?,
            hand_move: cap_sph(self.hand_move.fit_from(&start.hand_move)?, lim)?,
            final_hand: cap_sph(self.final_hand.fit_from(&start.final_hand)?, lim)?,
        })
    }
}

/// Statistics of one atomic action: add and remove an interval's features.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActionStats {
    limbs: [LimbStats; 2],
    duration: LogNormalStats,
}

impl ActionStats {
    /// Adds an interval.
    pub fn add(&mut self, f: &ActionFeatures) -> Result<(), DistError> {
        self.add_prepared(&f.prepare())
    }

    /// Removes an interval that was added.
    pub fn remove(&mut self, f: &ActionFeatures) -> Result<(), DistError> {
        self.remove_prepared(&f.prepare())
    }

    /// Adds a prepared interval.
    pub fn add_prepared(&mut self, f: &PreparedAction) -> Result<(), DistError> {
        self.limbs[0].add(&f.limbs[0])?;
        self.limbs[1].add(&f.limbs[1])?;
        self.duration.add_log(f.ln_frames)
    }

    /// Removes a prepared interval that was added.
    pub fn remove_prepared(&mut self, f: &PreparedAction) -> Result<(), DistError> {
        self.limbs[0].remove(&f.limbs[0])?;
        self.limbs[1].remove(&f.limbs[1])?;
        self.duration.remove_log(f.ln_frames)
    }

    /// Intervals held.
    pub fn count(&self) -> usize {
        self.duration.count()
    }

    /// The model; `pooled` (the fit of all intervals) when too few are held.
    /// Motion attributes are left `Moving`; the grammar builder sets them.
    pub fn fit(&self, pooled: &ActionModel, lim: &FitLimits) -> Result<ActionModel, DistError> {
        match self.scarce(pooled, lim) {
            Some(m) => Ok(m),
            None => self.fit_pooled(lim),
        }
    }

    /// `pooled` (with this count) when too few intervals are held to fit.
    fn scarce(&self, pooled: &ActionModel, lim: &FitLimits) -> Option<ActionModel> {
        (self.count() < lim.min_count.max(1)).then(|| ActionModel {
            count: self.count(),
            ..pooled.clone()
        })
    }

    /// The same model, with every iterative fit started at `start`'s
    /// parameters (see [`SufficientStats::fit_from`]): what the Gibbs sampler
    /// calls after one interval joined or left the action.
    pub fn fit_from(
        &mut self,
        pooled: &ActionModel,
        lim: &FitLimits,
        start: &ActionModel,
    ) -> Result<ActionModel, DistError> {
        if let Some(m) = self.scarce(pooled, lim) {
            return Ok(m);
        }
        Ok(ActionModel {
            limbs: [
                self.limbs[0].fit_from(lim, &start.limbs[0])?,
                self.limbs[1].fit_from(lim, &start.limbs[1])?,
            ],
            duration: cap_duration(self.duration.fit()?, lim)?,
            count: self.count(),
            motion: [Motion::Moving; 2],
        })
    }

    /// The model of these statistics with nothing to fall back on (for the pooled model).
    pub fn fit_pooled(&self, lim: &FitLimits) -> Result<ActionModel, DistError> {
        Ok(ActionModel {
            limbs: [self.limbs[0].fit(lim)?, self.limbs[1].fit(lim)?],
            duration: cap_duration(self.duration.fit()?, lim)?,
            count: self.count(),
            motion: [Motion::Moving; 2],
        })
    }
}

/// Statistics of one joint sub-task.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SubtaskStats {
    facing: VonMisesStats,
    base: Gaussian2Stats,
    final_distance: [[Spherical3Stats; 2]; 2],
    distance_change: [[Spherical3Stats; 2]; 2],
    object_final: [Spherical3Stats; 2],
    object_change: [Spherical3Stats; 2],
    duration: LogNormalStats,
}

impl SubtaskStats {
    /// Adds an interval.
    pub fn add(&mut self, f: &SubtaskFeatures) -> Result<(), DistError> {
        self.apply(&f.prepare(), true)
    }

    /// Removes an interval that was added.
    pub fn remove(&mut self, f: &SubtaskFeatures) -> Result<(), DistError> {
        self.apply(&f.prepare(), false)
    }

    /// Adds a prepared interval.
    pub fn add_prepared(&mut self, f: &PreparedSubtask) -> Result<(), DistError> {
        self.apply(f, true)
    }

    /// Removes a prepared interval that was added.
    pub fn remove_prepared(&mut self, f: &PreparedSubtask) -> Result<(), DistError> {
        self.apply(f, false)
    }

    fn apply(&mut self, f: &PreparedSubtask, add: bool) -> Result<(), DistError> {
        fn op<T: ?Sized, S: SufficientStats<T>>(
            s: &mut S,
            x: &T,
            add: bool,
        ) -> Result<(), DistError> {
            if add { s.add(x) } else { s.remove(x) }
        }
        let point = |s: &mut Spherical3Stats, p: &SphericalPoint| {
            if add {
                s.add_point(p)
            } else {
                s.remove_point(p)
            }
        };
        if add {
            self.facing.add_unit(&f.facing)?;
        } else {
            self.facing.remove_unit(&f.facing)?;
        }
        op(&mut self.base, &f.features.base, add)?;
        for l in 0..2 {
            for lp in 0..2 {
                point(&mut self.final_distance[l][lp], &f.final_distance[l][lp])?;
                point(&mut self.distance_change[l][lp], &f.distance_change[l][lp])?;
            }
        }
        if let Some((fin, chg)) = &f.object {
            for lp in 0..2 {
                point(&mut self.object_final[lp], &fin[lp])?;
                point(&mut self.object_change[lp], &chg[lp])?;
            }
        }
        if add {
            self.duration.add_log(f.ln_frames)
        } else {
            self.duration.remove_log(f.ln_frames)
        }
    }

    /// Intervals held.
    pub fn count(&self) -> usize {
        self.duration.count()
    }

    /// The model; `pooled` when too few intervals are held.
    pub fn fit(&self, pooled: &SubtaskModel, lim: &FitLimits) -> Result<SubtaskModel, DistError> {
        // Cold fits are rare (a chain's start and end); the copy keeps one
        // code path for both kinds.
        self.clone().fit_near(pooled, lim, None)
    }

    /// The same model, with every iterative fit started at `start`'s
    /// parameters (see [`SufficientStats::fit_from`]).
    pub fn fit_from(
        &mut self,
        pooled: &SubtaskModel,
        lim: &FitLimits,
        start: &SubtaskModel,
    ) -> Result<SubtaskModel, DistError> {
        self.fit_near(pooled, lim, Some(start))
    }

    fn fit_near(
        &mut self,
        pooled: &SubtaskModel,
        lim: &FitLimits,
        start: Option<&SubtaskModel>,
    ) -> Result<SubtaskModel, DistError> {
        if self.count() < lim.min_count.max(1) {
            return Ok(SubtaskModel {
                count: self.count(),
                ..pooled.clone()
            });
        }
        let mut m = self.fit_all(lim, start)?;
        if m.object.is_none() {
            m.object = pooled.object;
        }
        Ok(m)
    }

    /// The model of these statistics alone.
    pub fn fit_pooled(&self, lim: &FitLimits) -> Result<SubtaskModel, DistError> {
        self.clone().fit_all(lim, None)
    }

    fn fit_all(
        &mut self,
        lim: &FitLimits,
        start: Option<&SubtaskModel>,
    ) -> Result<SubtaskModel, DistError> {
        let sph = |s: &mut Spherical3Stats, m: Option<&Spherical3>| cap_sph(fit_near(s, m)?, lim);
        let grid = |s: &mut [[Spherical3Stats; 2]; 2],
                    m: Option<&[[Spherical3; 2]; 2]>|
         -> Result<[[Spherical3; 2]; 2], DistError> {
            let at = |l: usize, lp: usize| m.map(|g| &g[l][lp]);
            let [[a, b], [c, d]] = s;
            Ok([
                [sph(a, at(0, 0))?, sph(b, at(0, 1))?],
                [sph(c, at(1, 0))?, sph(d, at(1, 1))?],
            ])
        };
        let object = if self.object_final[0].count() >= lim.min_count.max(1) {
            let o = start.and_then(|m| m.object.as_ref());
            Some((
                [
                    sph(&mut self.object_final[0], o.map(|o| &o.0[0]))?,
                    sph(&mut self.object_final[1], o.map(|o| &o.0[1]))?,
                ],
                [
                    sph(&mut self.object_change[0], o.map(|o| &o.1[0]))?,
                    sph(&mut self.object_change[1], o.map(|o| &o.1[1]))?,
                ],
            ))
        } else {
            None
        };
        Ok(SubtaskModel {
            facing: cap_vm(fit_near(&mut self.facing, start.map(|m| &m.facing))?, lim)?,
            base: self.base.fit()?,
            final_distance: grid(&mut self.final_distance, start.map(|m| &m.final_distance))?,
            distance_change: grid(&mut self.distance_change, start.map(|m| &m.distance_change))?,
            object,
            duration: cap_duration(self.duration.fit()?, lim)?,
            count: self.count(),
            relations: Vec::new(),
        })
    }
}
