//! ROS 2 plumbing shared by the nodes (ros2-client 0.12 on RustDDS): the domain,
//! nodes, the QoS profiles of DESIGN.md section 5, and publishers of our
//! `swarm_msgs` types.

use anyhow::Context as _;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
};
use swarm_msgs::RosMessage;

/// The DDS domain: `ROS_DOMAIN_ID` (0 to 232, as ROS 2 allows), else 0.
/// ros2-client does not read the variable itself.
pub fn domain_id() -> anyhow::Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(text) if text.trim().is_empty() => Ok(0),
        Ok(text) => match text.trim().parse::<u16>() {
            Ok(id) if id <= 232 => Ok(id),
            _ => anyhow::bail!(
                "ROS_DOMAIN_ID is `{text}`; it must be a whole number from 0 to 232 (or unset for 0)"
            ),
        },
    }
}

/// A ROS 2 context on the domain [`domain_id`] names.
pub fn context() -> anyhow::Result<Context> {
    let domain = domain_id()?;
    Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|e| anyhow::anyhow!("opening DDS domain {domain}: {e:?}"))
}

/// A node called `name` in the root namespace (visible to `ros2 node list`).
pub fn node(context: &Context, name: &str) -> anyhow::Result<Node> {
    let node_name =
        NodeName::new("/", name).map_err(|e| anyhow::anyhow!("node name `{name}`: {e:?}"))?;
    context
        .new_node(node_name, NodeOptions::new().enable_rosout(true))
        .map_err(|e| anyhow::anyhow!("creating node `{name}`: {e:?}"))
}

/// Reliable, volatile, keep last `depth` (pose and goal topics).
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile::default()
        .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(50)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable, transient local, keep last 1 (`/arena/*`: late joiners get it).
pub fn latched() -> QosProfile {
    QosProfile::default()
        .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(50)))
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `pkg/msg/Type` as ros2-client names it.
pub fn type_name<M: RosMessage>() -> anyhow::Result<MessageTypeName> {
    let mut parts = M::TYPE_NAME.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(pkg), Some("msg"), Some(ty), None) => Ok(MessageTypeName::new(pkg, ty)),
        _ => anyhow::bail!("`{}` is not a pkg/msg/Type name", M::TYPE_NAME),
    }
}

/// A publisher of `M` on `topic` with `qos`.
pub fn publisher<M: RosMessage + serde::Serialize>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> anyhow::Result<Publisher<M>> {
    let name = Name::parse(topic).map_err(|e| anyhow::anyhow!("topic `{topic}`: {e:?}"))?;
    let topic_handle = node
        .create_topic(&name, type_name::<M>()?, qos)
        .map_err(|e| anyhow::anyhow!("creating topic {topic}: {e:?}"))?;
    node.create_publisher(&topic_handle, Some(qos.clone()))
        .map_err(|e| anyhow::anyhow!("publishing on {topic}: {e:?}"))
        .context("creating a publisher")
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::geometry_msgs::PoseStamped;

    #[test]
    fn type_names_split_into_package_and_type() {
        // The DDS type name rmw uses, as Fast DDS expects it.
        let t = type_name::<PoseStamped>().unwrap();
        assert_eq!(t.dds_msg_type(), "geometry_msgs::msg::dds_::PoseStamped_");
    }
}
