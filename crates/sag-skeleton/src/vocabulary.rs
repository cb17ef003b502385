//! One vocabulary of interactions.
//!
//! The paper's five interactions are the category names everywhere: in our
//! files, in grammars, on the command line. A dataset class that is the same
//! interaction is read under the paper's name (SBU `05` shaking hands and
//! NTU `A058` handshaking are `shake-hands`; SBU `07` exchanging object and
//! NTU `A056` giving object are `hand-over`); every other class keeps the
//! dataset's own name. The dataset's class itself is kept in
//! [`crate::Meta::source`], so nothing is lost by the mapping.

/// Shaking right hands (social etiquette).
pub const SHAKE_HANDS: &str = "shake-hands";
/// A high five with the right hands (social etiquette).
pub const HIGH_FIVE: &str = "high-five";
/// Pulling up a seated person (helping).
pub const PULL_UP: &str = "pull-up";
/// Waving at each other (social etiquette).
pub const WAVE_HANDS: &str = "wave-hands";
/// Handing over an object (collaboration).
pub const HAND_OVER: &str = "hand-over";

/// The paper's five interactions, in the order of its Table I.
pub const INTERACTIONS: [&str; 5] = [SHAKE_HANDS, HIGH_FIVE, PULL_UP, WAVE_HANDS, HAND_OVER];

/// Whether `name` is one of the paper's five interactions.
pub fn is_interaction(name: &str) -> bool {
    INTERACTIONS.contains(&name)
}

/// The SBU Kinect Interaction class of a folder code (`01`..`08`): its
/// category in our vocabulary and the dataset's own name for it.
pub fn sbu_class(code: &str) -> Option<(&'static str, &'static str)> {
    Some(match code {
        "01" => ("approaching", "approaching"),
        "02" => ("departing", "departing"),
        "03" => ("kicking", "kicking"),
        "04" => ("pushing", "pushing"),
        "05" => (SHAKE_HANDS, "shaking hands"),
        "06" => ("hugging", "hugging"),
        "07" => (HAND_OVER, "exchanging object"),
        "08" => ("punching", "punching"),
        _ => return None,
    })
}

/// The NTU RGB+D mutual action of an action number (`A050`..`A060`): its
/// category in our vocabulary and the dataset's own name for it. Other
/// actions are single-person and are named `ntu-aNNN`.
pub fn ntu_class(action: u32) -> (String, String) {
    let (ours, theirs) = match action {
        50 => ("punching", "punch/slap"),
        51 => ("kicking", "kicking"),
        52 => ("pushing", "pushing"),
        53 => ("patting-back", "pat on back"),
        54 => ("pointing-finger", "point finger"),
        55 => ("hugging", "hugging"),
        56 => (HAND_OVER, "giving object"),
        57 => ("touching-pocket", "touch pocket"),
        58 => (SHAKE_HANDS, "handshaking"),
        59 => ("walking-towards", "walking towards"),
        60 => ("walking-apart", "walking apart"),
        _ => {
            let name = format!("ntu-a{action:03}");
            return (name.clone(), name);
        }
    };
    (ours.to_owned(), theirs.to_owned())
}
