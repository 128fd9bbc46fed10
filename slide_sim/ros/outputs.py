"""The simulator's publishers: one per topic of the table, /tf where tf2_msgs exists.

Every message goes out as the bytes :mod:`slide_sim.recording.emitter` encoded (and
recorded): rclpy publishes serialised bytes as they are.
"""

from rclpy.event_handler import PublisherEventCallbacks

from slide_sim.messages import qos, topics
from slide_sim.recording.tf import TF_TOPIC
from slide_sim.recording.tf import message_type as tf_message_type
from slide_sim.topic_names import BRAKE_COMMAND, MARKERS, PARAMETER_EVENTS


class Outputs:
    """The publishers of ``node``, created from :data:`slide_sim.messages.topics.TOPICS`.

    ``on_state_matched(info)``, if given, is each state topic's matched-event callback (a
    reader matched or left; rclpy's ``QoSPublisherMatchedInfo``), run by the executor.
    """

    def __init__(self, node, on_state_matched=None):
        state = {t.name for t in topics.STATE_TOPICS}

        def events(name):
            if on_state_matched is None or name not in state:
                return None
            return PublisherEventCallbacks(matched=on_state_matched)
        self.by_topic = {t.name: node.create_publisher(t.kind, t.name, t.qos(),
                                                       event_callbacks=events(t.name))
                         for t in topics.TOPICS
                         if t.name not in (BRAKE_COMMAND, PARAMETER_EVENTS)}
        self.state = [self.by_topic[t.name] for t in topics.STATE_TOPICS]
        # rclpy's Publisher.publish checks the type and takes the handle per call: 2.5 µs
        # against 1.3 µs for the handle's publish_raw. The step's bytes are bytes, and the
        # publishers live as long as the node, whose loop is the only thread that publishes.
        self._raw = [pub.handle.publish_raw for pub in self.state]
        kind = tf_message_type()  # None where tf2_msgs is not installed: recorded only
        self.tf = node.create_publisher(kind, TF_TOPIC, qos.tf_qos()) if kind else None

    def topic_names(self) -> dict[str, str]:
        """Each topic as the code names it -> the name it is published on (ns, remaps)."""
        names = {name: pub.topic_name for name, pub in self.by_topic.items()}
        if self.tf is not None:
            names[TF_TOPIC] = self.tf.topic_name
        return names

    def send_first(self, data: list[bytes]) -> None:
        """Publish the first state topics' bytes (the emitter's ``first``: the motion)."""
        for publish, message in zip(self._raw, data, strict=False):
            publish(message)

    def send(self, step, start: int = 0) -> None:
        """Publish a :class:`slide_sim.recording.emitter.StepBytes` from state topic ``start``.

        ``start`` is ``step.handed_on`` after :meth:`send_first` took the first ones; a
        re-send passes 0, the whole state again.
        """
        for publish, data in zip(self._raw[start:], step.published[start:], strict=True):
            publish(data)
        if step.tf is not None and self.tf is not None:
            self.tf.publish(step.tf)
        if step.markers is not None:
            self.by_topic[MARKERS].publish(step.markers)
