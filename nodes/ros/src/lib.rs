//! ROS 2 plumbing shared by the nodes (ros2-client 0.12 on RustDDS): the domain
//! and discovery range, nodes, the QoS profiles of our topics (reliable, latched,
//! best effort), publishers and subscriptions of our `swarm_msgs` types (each
//! announcing its type's RIHS01 hash, as rmw does), rmw's `ros_discovery_info`,
//! SIGINT and SIGTERM, and the runtime.

use anyhow::Context as _;
use ros2_client::dds::rustdds::policy::UserData;
use ros2_client::dds::rustdds::{
    DomainParticipantBuilder, QosPolicies, TopicDescription as _, TopicKind,
};
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, Subscription,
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

/// Whether `ROS_AUTOMATIC_DISCOVERY_RANGE` keeps discovery on this host
/// (`LOCALHOST`, as ROS 2 Iron and later read it; `demo` sets it for its nodes).
pub fn localhost_only() -> anyhow::Result<bool> {
    match std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE") {
        Err(_) => Ok(false),
        Ok(text) => match text.trim().to_ascii_uppercase().as_str() {
            "" | "SUBNET" | "SYSTEM_DEFAULT" => Ok(false),
            "LOCALHOST" => Ok(true),
            _ => anyhow::bail!(
                "ROS_AUTOMATIC_DISCOVERY_RANGE is `{text}`; use LOCALHOST, SUBNET or SYSTEM_DEFAULT (or leave it unset)"
            ),
        },
    }
}

/// A ROS 2 context on the domain [`domain_id`] names, on loopback only when
/// [`localhost_only`] says so.
pub fn context() -> anyhow::Result<Context> {
    context_on(domain_id()?, localhost_only()?)
}

/// A ROS 2 context on DDS domain `domain`, on loopback only if `localhost`.
pub fn context_on(domain: u16, localhost: bool) -> anyhow::Result<Context> {
    let mut builder = DomainParticipantBuilder::new(domain);
    if localhost {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder
        .build()
        .map_err(|e| anyhow::anyhow!("opening DDS domain {domain}: {e:?}"))?;
    Context::from_domain_participant(participant)
        .map_err(|e| anyhow::anyhow!("opening a ROS 2 context on DDS domain {domain}: {e:?}"))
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

/// The DDS user data rmw gives an endpoint whose type has the RIHS01 hash
/// `hash`: `typehash=RIHS01_<64 hex digits>;`. rmw reads it back from each
/// remote endpoint's discovery announcement, and `ros2 topic info -v` shows it
/// as `Topic type hash` (`INVALID` without it).
pub fn type_hash_user_data(hash: &str) -> UserData {
    UserData {
        value: format!("typehash={hash};").into_bytes(),
    }
}

/// The DDS QoS of a topic of type `M` with profile `qos`: the profile, plus
/// `M`'s type hash as user data ([`type_hash_user_data`]) when `swarm_msgs`
/// knows it (it knows every one of its types').
pub fn topic_qos<M: RosMessage>(qos: &QosProfile) -> QosPolicies {
    let dds = QosPolicies::from(qos);
    match M::DEFINITION.type_hash {
        Some(hash) => dds.with_user_data(type_hash_user_data(hash)),
        None => dds,
    }
}

/// The ROS topic `topic` of message type `M`, with the DDS QoS [`topic_qos`]
/// gives it. ros2-client's QoS profile has no user data, so the topic is made
/// again on the node's DDS participant, under the DDS name and type
/// ros2-client chose: each writer and reader of it inherits the topic's user
/// data (the QoS profile it is given has none to override it with).
fn topic_of<M: RosMessage>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> anyhow::Result<ros2_client::dds::rustdds::Topic> {
    let name = Name::parse(topic).map_err(|e| anyhow::anyhow!("topic `{topic}`: {e:?}"))?;
    let plain = node
        .create_topic(&name, type_name::<M>()?, qos)
        .map_err(|e| anyhow::anyhow!("creating topic {topic}: {e:?}"))?;
    let participant = plain
        .participant()
        .with_context(|| format!("creating topic {topic}: the DDS participant is gone"))?;
    participant
        .create_topic(
            plain.name(),
            plain.get_type().name().to_string(),
            &topic_qos::<M>(qos),
            TopicKind::NoKey,
        )
        .map_err(|e| anyhow::anyhow!("creating topic {topic} with its type hash: {e:?}"))
}

/// A publisher of `M` on `topic` with `qos`, announcing `M`'s type hash
/// ([`topic_qos`]).
pub fn publisher<M: RosMessage + serde::Serialize>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> anyhow::Result<Publisher<M>> {
    let topic_handle = topic_of::<M>(node, topic, qos)?;
    node.create_publisher(&topic_handle, Some(qos.clone()))
        .map_err(|e| anyhow::anyhow!("publishing on {topic}: {e:?}"))
        .context("creating a publisher")
}

/// A subscription to `M` on `topic` with `qos`, announcing `M`'s type hash
/// ([`topic_qos`]). A subscription is always typed by one of our
/// `swarm_msgs` types, so it has a hash even on a topic found at run time;
/// a topic of a type we do not carry gets no subscription here at all.
pub fn subscription<M: RosMessage + serde::de::DeserializeOwned + 'static>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> anyhow::Result<Subscription<M>> {
    let topic_handle = topic_of::<M>(node, topic, qos)?;
    node.create_subscription(&topic_handle, Some(qos.clone()))
        .map_err(|e| anyhow::anyhow!("subscribing to {topic}: {e:?}"))
}

/// rmw's `ros_discovery_info`: each DDS participant's ROS nodes with their
/// readers and writers, as ROS 2's graph tools read it (to tell which node wrote
/// a message). Reliable, transient local and keep all, as rmw's own reader; the
/// DDS topic has no `rt/` prefix, so `ros2 topic list` never shows it. Read
/// here rather than through ros2-client's spinner, which also opens a `/clock`
/// reader typed `builtin_interfaces/msg/Time` outside any node: an endpoint no
/// ROS user expects. Announces `rmw_dds_common/msg/ParticipantEntitiesInfo`'s
/// type hash, as rmw's reader does.
pub fn discovery_info(
    context: &Context,
    node: &mut Node,
) -> anyhow::Result<Subscription<ros2_client::entities_info::ParticipantEntitiesInfo>> {
    let qos = QosProfile::default()
        .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(50)))
        .durability(Durability::TransientLocal)
        .history(History::KeepAll);
    let plain = context
        .create_topic(
            ros2_client::builtin_topics::ros_discovery::TOPIC_NAME.to_string(),
            MessageTypeName::new("rmw_dds_common", "ParticipantEntitiesInfo"),
            &qos,
        )
        .map_err(|e| anyhow::anyhow!("creating the ros_discovery_info topic: {e:?}"))?;
    // Made again with the type hash, as `topic_of` does for our own types.
    let topic = context
        .domain_participant()
        .create_topic(
            plain.name(),
            plain.get_type().name().to_string(),
            &QosPolicies::from(&qos).with_user_data(type_hash_user_data(
                ros2_client::builtin_topics::ros_discovery::TYPE_HASH,
            )),
            TopicKind::NoKey,
        )
        .map_err(|e| anyhow::anyhow!("creating the ros_discovery_info topic: {e:?}"))?;
    node.create_subscription(&topic, Some(qos))
        .map_err(|e| anyhow::anyhow!("subscribing to ros_discovery_info: {e:?}"))
}

/// Best effort, volatile, keep last `depth` (a subscription that hears any writer).
pub fn best_effort(depth: usize) -> QosProfile {
    QosProfile::default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Nanoseconds since the Unix epoch, now.
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Resolves when the process gets SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// A two-thread tokio runtime for a node.
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")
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

    #[test]
    fn topics_carry_their_type_hash_as_rmw_writes_it() {
        let qos = topic_qos::<PoseStamped>(&reliable(10));
        let hash = PoseStamped::DEFINITION.type_hash.unwrap();
        let text = String::from_utf8(qos.user_data().unwrap().value).unwrap();
        assert_eq!(text, format!("typehash={hash};"));
        // The profile's policies are kept.
        let plain = QosPolicies::from(&reliable(10));
        assert_eq!(qos.history(), plain.history());
        assert_eq!(qos.reliability(), plain.reliability());
        assert_eq!(qos.durability(), plain.durability());
    }
}
