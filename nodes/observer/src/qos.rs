//! The QoS choice, without DDS: what the observer subscribes with, given what a
//! topic's publishers offer (reliable when all of them offer it, else best
//! effort, as rosbag2 does; transient local when all of them are), and the
//! offered profiles as the bag's metadata records them.

use swarm_bags::qos::{Durability, QosProfile, Reliability};

/// What one publisher offers: (reliable, transient local).
pub(crate) type Offer = (bool, bool);

/// What to subscribe with: (reliable, transient local).
pub(crate) fn subscription_qos(offered: &[Offer]) -> Offer {
    let reliable = offered.iter().all(|o| o.0);
    let transient = offered.iter().all(|o| o.1);
    (reliable, transient)
}

/// The offered profiles as rosbag2 records them in `metadata.yaml`.
pub(crate) fn bag_qos(offers: &[Offer]) -> Vec<QosProfile> {
    offers
        .iter()
        .map(|&(reliable, transient)| {
            let mut q = QosProfile::new(
                if reliable {
                    Reliability::Reliable
                } else {
                    Reliability::BestEffort
                },
                if transient {
                    Durability::TransientLocal
                } else {
                    Durability::Volatile
                },
                0,
            );
            // Discovery does not carry the publisher's history (rosbag2 records
            // `unknown` with depth 0 too).
            q.history = "unknown".into();
            q
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_best_effort_or_volatile_publisher_decides() {
        assert_eq!(
            subscription_qos(&[(true, true), (true, true)]),
            (true, true)
        );
        assert_eq!(
            subscription_qos(&[(true, true), (false, true)]),
            (false, true)
        );
        assert_eq!(
            subscription_qos(&[(true, false), (true, true)]),
            (true, false)
        );
    }

    #[test]
    fn the_bag_records_each_offer_with_unknown_history() {
        let q = bag_qos(&[(true, false), (false, true)]);
        assert_eq!(q.len(), 2);
        assert!(q.iter().all(|p| p.history == "unknown"));
    }
}
