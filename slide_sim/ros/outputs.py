"""The simulator's publishers: one per topic of the table, /tf where tf2_msgs exists.

Every message goes out as the bytes :mod:`slide_sim.recording.emitter` encoded (and
recorded): rclpy publishes serialised bytes as they are.

A state topic (and /tf) that no reader has matched is not published: its QoS is volatile,
so DDS would deliver the message to nobody, and a step's publishes (each costs the same in
Fast DDS, reader or not) are most of a ``max`` step. Which topics have readers is read
every ``REFRESH_PERIOD`` of wall time and at once when a reader matches (the publishers'
matched events): a reader that matches misses at most that long after DDS matched it, less
than discovery itself takes. The recording is unaffected: it records every step.
"""

import time

from rclpy.event_handler import PublisherEventCallbacks

from slide_sim.messages import qos, topics
from slide_sim.recording.tf import TF_TOPIC
from slide_sim.recording.tf import message_type as tf_message_type
from slide_sim.topic_names import BRAKE_COMMAND, MARKERS, PARAMETER_EVENTS

REFRESH_PERIOD = 0.005  # s of wall time between two reads of the state topics' reader counts


def _unread(data) -> None:
    """Stand in for the publish of a topic no reader has matched."""


class Outputs:
    """The publishers of ``node``, created from :data:`slide_sim.messages.topics.TOPICS`.

    ``riders``: the riders on the line; each has its own state topics
    (:func:`slide_sim.messages.topics.step_topics`).

    ``on_state_matched(info)``, if given, is each state topic's matched-event callback (a
    reader matched or left; rclpy's ``QoSPublisherMatchedInfo``), run by the executor.
    """

    def __init__(self, node, on_state_matched=None, riders: int = 1):
        layout = topics.step_topics(riders)
        state = {e.name for e in layout}

        def matched(info):
            self._next_refresh = 0.0  # the next send reads the reader counts again
            if on_state_matched is not None:
                on_state_matched(info)

        def events(name):
            return PublisherEventCallbacks(matched=matched) if name in state else None
        # The state topics in the step's order (several riders: each rider's under
        # rider_<i>/), then the others of the table.
        rows = [(e.name, e.topic) for e in layout] + [
            (t.name, t) for t in topics.TOPICS
            if t.state is None and t.name not in (BRAKE_COMMAND, PARAMETER_EVENTS)]
        self.by_topic = {name: node.create_publisher(t.kind, name, t.qos(),
                                                     event_callbacks=events(name))
                         for name, t in rows}
        self.state = [self.by_topic[e.name] for e in layout]
        # rclpy's Publisher.publish checks the type and takes the handle per call, about twice
        # the handle's publish_raw. The step's bytes are bytes, and the
        # publishers live as long as the node, whose loop is the only thread that publishes.
        self._raw = [pub.handle.publish_raw for pub in self.state]
        kind = tf_message_type()  # None where tf2_msgs is not installed: recorded only
        self.tf = node.create_publisher(kind, TF_TOPIC, qos.tf_qos(),
                                        event_callbacks=PublisherEventCallbacks(
                                            matched=matched)) if kind else None
        self._sends = list(self._raw)  # per state topic: its publish, or _unread
        self._read = True  # some state topic has a reader
        self._tf_read = True
        self._next_refresh = 0.0

    def topic_names(self) -> dict[str, str]:
        """Each topic as the code names it -> the name it is published on (ns, remaps)."""
        names = {name: pub.topic_name for name, pub in self.by_topic.items()}
        if self.tf is not None:
            names[TF_TOPIC] = self.tf.topic_name
        return names

    def _refresh(self) -> None:
        now = time.perf_counter()
        if now >= self._next_refresh:
            self._next_refresh = now + REFRESH_PERIOD
            self._sends = [raw if pub.get_subscription_count() else _unread
                           for raw, pub in zip(self._raw, self.state, strict=True)]
            self._read = any(send is not _unread for send in self._sends)
            self._tf_read = self.tf is not None and self.tf.get_subscription_count() > 0

    def send_first(self, data: list[bytes]) -> None:
        """Publish the first state topics' bytes (the emitter's ``first``: the motion)."""
        self._refresh()
        if self._read:
            for publish, message in zip(self._sends, data, strict=False):
                publish(message)

    def send(self, step, start: int = 0) -> None:
        """Publish a :class:`slide_sim.recording.emitter.StepBytes` from state topic ``start``.

        ``start`` is ``step.handed_on`` after :meth:`send_first` took the first ones (and
        read the reader counts for the step); a re-send passes 0, the whole state again.
        """
        if not start:
            self._refresh()
        if self._read:
            for publish, data in zip(self._sends[start:], step.published[start:],
                                     strict=True):
                publish(data)
        if step.tf is not None and self._tf_read:
            self.tf.publish(step.tf)
        if step.markers is not None:
            self.by_topic[MARKERS].publish(step.markers)
