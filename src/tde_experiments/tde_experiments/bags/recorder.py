"""
Record ROS 2 topics into a rosbag2 bag without rosbag2: rclpy subscriptions + ``rosbags``.

:class:`BagRecorder` subscribes with ``raw=True``, so every message arrives as its serialized
CDR bytes and is written as is: nothing is deserialized in Python. The bag is a rosbag2
directory (``metadata.yaml`` version 9, the Jazzy format, plus one storage file), in the
``mcap`` storage that Jazzy's ``ros2 bag record`` writes by default (``sqlite3`` on request).
Every topic's message definition is embedded (the mcap schema, or sqlite3's
``message_definitions`` table) in the form rosbag2 itself writes: the type's ``.msg`` file
followed by the ``.msg`` file of every type it uses, each after a ``MSG: pkg/Type`` separator,
read from the packages' share folders (``get_package_share_directory``), so the custom
``tde_msgs`` types are in the file too. The type hash (RIHS01) comes from the publishers or the
package's type description; the offered QoS profiles are those of the publishers.

Bag timestamps (``time_source``)
--------------------------------
rosbag2 stamps each message with its receive time. In the lockstep and sim-time runs of this
project the receive time says little (the simulation runs faster or slower than the wall
clock, and the recorder may lag); the simulated time at which the sample was taken is what
matters, and it is in the message. So, by default (``time_source='header'``):

* a message whose first field is a ``std_msgs/Header`` (JointState, ControllerState,
  GroundTruth, ...) is stored at its ``header.stamp``, and a ``rosgraph_msgs/Clock`` at its
  ``clock``; the stamp is read from bytes 4..12 of the CDR data, without deserializing;
* any other message (``std_msgs/Float64MultiArray`` on ``effort_controller/commands``, and
  also ``/rosout`` and ``/parameter_events``, whose bare ``stamp`` is wall time) is stored at
  the latest stamp the recorder has seen on any topic, i.e. the current simulated time as far
  as the recorder knows (exact to within the recorder's processing order, about one control
  step in lockstep); messages that arrive before any stamp was seen are held back (at most
  :data:`MAX_HELD`) and stored at the first stamp;
* if no stamped topic is recorded, or no stamped message ever arrives, those messages get
  their receive time (node clock).

Transient-local history from before the recording (header mode): a publisher with transient
local durability hands a new subscriber its last messages at once, published before the
recorder subscribed, perhaps minutes earlier (the controller's ``~/state`` keeps 100, from
whenever someone last subscribed). At their own stamps they would open the bag with a block
of old messages and a gap, so that the live data seemed to start seconds late. So a stamped
topic is subscribed with volatile durability: it is recorded from the subscription on
(``keep_history=True`` adapts to the publishers as rosbag2 does and writes the history at its
stamps). An unstamped topic still adapts: its history (a latched current value such as
``/puma_sim/paused``) is stored at the first stamp, inside the recording. In receive mode
every topic adapts, as in rosbag2 (history at its receive time, the start of the recording).

Stamps before 1970 (negative seconds) are stored as 0. ``time_source='receive'`` gives the
rosbag2 behaviour: the node's clock at reception (sim time if the node uses ``use_sim_time``).
The choice is stored in the bag's ``custom_data`` as ``tde_fuzzy.time_source``. Either way
``ros2 bag play`` replays in bag time; with the default a sim-time run starts at t = 0 s
(1970-01-01 in ``ros2 bag info``), which is correct, if surprising.

Run configuration
-----------------
The configuration of a run goes into the bag's metadata as rosbag2 ``custom_data`` (a string
map, in ``metadata.yaml`` and in the mcap file's ``rosbag2`` metadata record): the key
:data:`RUN_CONFIG_KEY` holds a JSON object (for example the controller's parameters, with
``m_bar``, ``kp``, ``kd`` and ``law``). ``ros2 bag record --custom-data KEY=VALUE`` can write
the same key. :mod:`.bag_reader` reads it back (or a sidecar ``run_config.json`` in the bag).

QoS
---
Each subscription is reliable with a deep queue (``depth``, default 5000 messages, 10 s of a
500 Hz topic; Fast DDS keeps at most 5000 samples per reader anyway, its default
``max_samples``) so that nothing is lost when the recorder falls behind for a while. As
``ros2 bag record`` does, it adapts to the publishers: best effort if any publisher is best
effort, transient local if all publishers are (then a late recorder still gets their history).
In lockstep runs the simulator waits for the controller, not for the recorder: the recorder
must keep up on average (measured: about 30 us of CPU per message with rclpy's
EventsExecutor, which ``record`` uses, about 90 us with the SingleThreadedExecutor; of that
about 6 us is the writing itself).
"""

from __future__ import annotations

import functools
import importlib
import json
import os
import re
import struct
import threading
import time
from typing import Iterable, Mapping, NamedTuple, Optional, Sequence, Union

__all__ = ['MAX_HELD', 'RUN_CONFIG_KEY', 'TIME_SOURCE_KEY', 'BagRecorder', 'TopicTiming',
           'message_definition', 'normalize_type_name', 'type_hash']

#: custom_data key of the run configuration (a JSON object).
RUN_CONFIG_KEY = 'tde_fuzzy.run_config'
#: custom_data key that says which time the bag timestamps are (``header`` or ``receive``).
TIME_SOURCE_KEY = 'tde_fuzzy.time_source'

IDL_SEPARATOR = '=' * 80 + '\n'
_PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'))
# A field line of a .msg file: optional leading blanks, a type (with an optional array or
# bound suffix), a blank. Comment lines start with '#' and do not match.
_FIELD_TYPE = re.compile(r'^\s*([A-Za-z0-9_/]+)(?:<=\d+)?(?:\[[^\]]*\])?\s', re.MULTILINE)
_STAMP_LE = struct.Struct('<iI')
_STAMP_BE = struct.Struct('>iI')
_HEADER_TYPES = ('std_msgs/Header', 'std_msgs/msg/Header')
#: Messages held back (unstamped, before the first stamp) at most; later ones get their
#: receive time.
MAX_HELD = 100000

TopicArg = Union[str, Sequence[str]]


def normalize_type_name(type_name: str) -> str:
    """Return ``pkg/msg/Type`` for ``pkg/msg/Type`` or ``pkg/Type``; raise ValueError."""
    parts = type_name.strip().split('/')
    if len(parts) == 2 and all(parts):
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and all(parts):
        return type_name.strip()
    raise ValueError(f'message type {type_name!r}: expected pkg/msg/Type')


def _share_directory(package: str) -> str:
    from ament_index_python.packages import get_package_share_directory
    return get_package_share_directory(package)


def _read_msg_file(type_name: str) -> str:
    package, _, name = normalize_type_name(type_name).split('/')
    try:
        path = os.path.join(_share_directory(package), 'msg', name + '.msg')
    except LookupError as err:  # PackageNotFoundError is a LookupError
        raise LookupError(f'{type_name}: package {package} not found ({err})') from None
    try:
        with open(path, encoding='utf-8') as f:
            return f.read()
    except OSError:
        raise LookupError(f'{type_name}: no message definition {path}') from None


def _dependencies(text: str, package: str) -> list[str]:
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name in _PRIMITIVES:
            continue
        found.add(name if '/' in name else f'{package}/{name}')
    return sorted(found)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """
    Return the full ``ros2msg`` definition of a message type, as rosbag2 embeds it.

    That is the type's ``.msg`` file, then, for every type it depends on (recursively, each
    once), a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` file. The
    files are looked up in the packages' share folders. Raises LookupError if a file is
    missing.
    """
    seen = set()

    def expand(name: str) -> str:
        package = name.split('/')[0]
        text = _read_msg_file(name)
        for dep in _dependencies(text, package):
            key = normalize_type_name(dep)
            if key in seen:
                continue
            seen.add(key)
            text += '\n' + IDL_SEPARATOR + f'MSG: {dep}\n' + expand(dep)
        return text

    seen.add(normalize_type_name(type_name))
    return expand(type_name)


def type_hash(type_name: str) -> str:
    """Return the RIHS01 hash of a message type from its package's type description JSON."""
    package, _, name = normalize_type_name(type_name).split('/')
    try:
        path = os.path.join(_share_directory(package), 'msg', name + '.json')
        with open(path, encoding='utf-8') as f:
            hashes = json.load(f).get('type_hashes', [])
    except (LookupError, OSError, ValueError):
        return ''
    for entry in hashes:
        if entry.get('type_name') == normalize_type_name(type_name):
            return str(entry.get('hash_string', ''))
    return ''


def _fallback_definition(type_name: str, msgdef: str, digest: str) -> tuple[str, str]:
    """
    Complete a definition or hash that the share folders did not give, with rosbags.

    The hash is computed from ``msgdef`` if there is one, else both come from rosbags' own
    Jazzy type store; a type unknown there keeps an empty definition and a zero hash.
    """
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores

    name = normalize_type_name(type_name)
    try:
        if msgdef:
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(msgdef, name))
            return msgdef, digest or store.hash_rihs01(name)
        store = get_typestore(Stores.ROS2_JAZZY)
        text, _ = store.generate_msgdef(name, ros_version=2)
        return text, digest or store.hash_rihs01(name)
    except Exception:  # noqa: B902 -- rosbags raises its own errors for unknown types
        return msgdef, digest or 'RIHS01_' + '0' * 64


def _jsonable(value):
    """Return a JSON-serializable stand-in for ``value`` (numpy arrays and scalars, ...)."""
    for method in ('tolist', 'item'):
        if hasattr(value, method):
            try:
                return getattr(value, method)()
            except (TypeError, ValueError):
                pass
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    return str(value)


def _message_class(type_name: str):
    package, _, name = normalize_type_name(type_name).split('/')
    module = importlib.import_module(f'{package}.msg')
    return getattr(module, name)


def _is_stamped(type_name: str, msg_class) -> bool:
    """Return True for rosgraph_msgs/Clock and messages whose first field is a Header."""
    if normalize_type_name(type_name) == 'rosgraph_msgs/msg/Clock':
        return True
    fields = msg_class.get_fields_and_field_types()
    return next(iter(fields.values()), '') in _HEADER_TYPES


def _duration(d):
    from rosbags.interfaces import QosTime
    ns = int(d.nanoseconds)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def _rosbags_qos(profile):
    """Convert an rclpy QoSProfile to the rosbags Qos of the metadata (same enum values)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability)

    def enum(cls, value, unknown):
        try:
            return cls(int(value))
        except ValueError:
            return unknown

    return Qos(
        history=enum(QosHistory, profile.history, QosHistory.UNKNOWN),
        depth=int(profile.depth),
        reliability=enum(QosReliability, profile.reliability, QosReliability.UNKNOWN),
        durability=enum(QosDurability, profile.durability, QosDurability.UNKNOWN),
        deadline=_duration(profile.deadline),
        lifespan=_duration(profile.lifespan),
        liveliness=enum(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
        liveliness_lease_duration=_duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


class TopicTiming(NamedTuple):
    """When a topic was subscribed and its first message written (``time.monotonic()``)."""

    subscribed: float
    first_message: Optional[float]
    first_stamp_ns: Optional[int]
    last_stamp_ns: Optional[int]


class _Topic:
    """One recorded topic: its subscription, bag connection, count and timing."""

    __slots__ = ('name', 'type', 'stamped', 'subscription', 'connection', 'count',
                 'subscribed', 'first_message', 'first_stamp', 'last_stamp')

    def __init__(self, name: str, type_name: str, stamped: bool):
        self.name = name
        self.type = type_name
        self.stamped = stamped
        self.subscription = None
        self.connection = None
        self.count = 0
        self.subscribed = time.monotonic()
        self.first_message: Optional[float] = None
        self.first_stamp: Optional[int] = None
        self.last_stamp: Optional[int] = None


class BagRecorder:
    """
    Record topics of a running ROS graph into a rosbag2 bag (mcap by default).

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the subscriptions; the caller spins it (any executor; callbacks
        may run in several threads).
    output : str
        The bag directory to create; it must not exist.
    topics : iterable of str or (str, str)
        Topics to record: a name (its type is discovered from the graph once a publisher
        appears) or a (name, type) pair (subscribed at once, type ``pkg/msg/Type``).
        Relative names are resolved against the node's namespace.
    all_topics : bool
        Also record every topic that appears in the graph (not hidden ones unless
        ``include_hidden``), like ``ros2 bag record --all``.
    storage : {'mcap', 'sqlite3'}
        rosbag2 storage plugin.
    time_source : {'header', 'receive'}
        What the bag timestamps are; see the module documentation.
    depth : int
        History depth of each subscription (reliable QoS).
    run_config : mapping, optional
        The run configuration, stored as JSON in ``custom_data`` under
        :data:`RUN_CONFIG_KEY`; may also be given later with :meth:`set_run_config`.
    custom_data : mapping of str to str, optional
        More ``custom_data`` entries.
    exclude : iterable of str
        Topic names never recorded (with ``all_topics``).
    discovery_period : float
        Wall-clock seconds between graph look-ups for topics still to be subscribed.
    keep_history : bool
        Header mode: subscribe to stamped topics transient-local too if their publishers
        are, and write their history from before the recording at its stamps (see the module
        documentation); by default they are subscribed volatile.

    Examples
    --------
    In-process, e.g. by an experiment that spins ``node`` itself::

        recorder = BagRecorder(node, 'runs/tdc', [
            ('/tde_fuzzy_controller/state', 'tde_msgs/msg/ControllerState'),
            ('/puma_sim/ground_truth', 'tde_msgs/msg/GroundTruth')],
            run_config={'law': 'tdc', 'm_bar': [0.789, 0.713, 0.357]})
        recorder.start()      # subscribes; spin the node while the run goes on
        ...
        recorder.close()      # flushes, writes metadata.yaml; recorder.counts per topic

    Giving the types subscribes before the publishers exist, so a lockstep run loses nothing
    at its start.

    """

    def __init__(self, node, output: str, topics: Iterable[TopicArg] = (), *,
                 all_topics: bool = False, storage: str = 'mcap',
                 time_source: str = 'header', depth: int = 5000,
                 run_config: Optional[Mapping] = None,
                 custom_data: Optional[Mapping[str, str]] = None,
                 include_hidden: bool = False, exclude: Iterable[str] = (),
                 discovery_period: float = 0.25, keep_history: bool = False):
        if storage not in ('mcap', 'sqlite3'):
            raise ValueError(f'storage: expected mcap or sqlite3, got {storage!r}')
        if time_source not in ('header', 'receive'):
            raise ValueError(f'time_source: expected header or receive, got {time_source!r}')
        if int(depth) < 1:
            raise ValueError(f'depth: must be >= 1, got {depth}')
        if os.path.exists(output):
            raise FileExistsError(f'{output} exists already; a bag is never overwritten')
        self._node = node
        self._output = os.fspath(output)
        self._storage = storage
        self._time_source = time_source
        self._depth = int(depth)
        self._all = bool(all_topics)
        self._include_hidden = bool(include_hidden)
        self._exclude = {self._resolve(t) for t in exclude}
        self._period = float(discovery_period)
        self._keep_history = bool(keep_history)
        self._requested: dict[str, Optional[str]] = {}
        for item in topics:
            if isinstance(item, str):
                name, type_name = item, None
            else:
                name, type_name = item
                type_name = normalize_type_name(type_name)
            self._requested[self._resolve(name)] = type_name
        if not self._requested and not self._all:
            raise ValueError('nothing to record: give topics or all_topics=True')
        self._custom: dict[str, str] = {TIME_SOURCE_KEY: time_source}
        for key, value in (custom_data or {}).items():
            self._custom[str(key)] = str(value)
        if run_config is not None:
            self.set_run_config(run_config)
        self._topics: dict[str, _Topic] = {}
        self._skipped: dict[str, str] = {}
        self._lock = threading.Lock()
        self._writer = None
        self._timer = None
        self._latest_ns = -1          # latest stamp seen, ns (header mode)
        self._held: list = []         # (topic, data, receive ns) before any stamp was seen
        self._stamped_topics = 0      # subscribed topics that carry a stamp
        self._closed = False
        self.start_wall: Optional[float] = None
        self.stop_wall: Optional[float] = None

    # -- public API ---------------------------------------------------------------------------

    @property
    def path(self) -> str:
        """Return the bag directory."""
        return self._output

    @property
    def counts(self) -> dict[str, int]:
        """Return the messages written so far per subscribed topic."""
        return {name: t.count for name, t in self._topics.items()}

    @property
    def message_count(self) -> int:
        """Return the messages written so far, all topics."""
        return sum(t.count for t in self._topics.values())

    @property
    def topics(self) -> dict[str, str]:
        """Return the subscribed topics and their types."""
        return {name: t.type for name, t in self._topics.items()}

    @property
    def pending(self) -> list[str]:
        """Return the requested topics not subscribed yet (type not known yet; skipped not)."""
        return [name for name in self._requested
                if name not in self._topics and name not in self._skipped]

    @property
    def timing(self) -> dict[str, TopicTiming]:
        """Return, per subscribed topic, when it was subscribed and first written."""
        return {name: TopicTiming(t.subscribed, t.first_message, t.first_stamp, t.last_stamp)
                for name, t in self._topics.items()}

    def matched(self) -> dict[str, int]:
        """Return, per subscribed topic, the number of publishers matched now."""
        counts = {}
        for name, topic in self._topics.items():
            try:
                counts[name] = topic.subscription.get_publisher_count()
            except Exception:  # noqa: B902 -- destroyed at close
                counts[name] = 0
        return counts

    @property
    def skipped(self) -> dict[str, str]:
        """Return topics that cannot be recorded, with the reason."""
        return dict(self._skipped)

    def resolve(self, name: str) -> str:
        """Return the full name of a topic, as the recorder keys it."""
        return self._resolve(name)

    def set_run_config(self, config: Mapping) -> None:
        """
        Store ``config`` as the run configuration of the bag (JSON in ``custom_data``).

        Numpy arrays and scalars become lists and numbers; other objects that JSON does not
        know become their ``str``.
        """
        self._custom[RUN_CONFIG_KEY] = json.dumps(dict(config), sort_keys=True,
                                                  default=_jsonable)

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one ``custom_data`` entry of the bag metadata (before :meth:`close`)."""
        self._custom[str(key)] = str(value)

    def start(self) -> None:
        """Create the bag and subscribe to every topic whose type is known."""
        if self._writer is not None or self._closed:
            raise RuntimeError('BagRecorder.start: already started')
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rclpy.clock import Clock, ClockType

        plugin = StoragePlugin.MCAP if self._storage == 'mcap' else StoragePlugin.SQLITE3
        writer = Writer(self._output, version=9, storage_plugin=plugin)
        writer.open()
        self._writer = writer
        self.start_wall = time.monotonic()
        self.discover()
        if self.pending or self._all:
            self._timer = self._node.create_timer(
                self._period, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def discover(self) -> None:
        """Subscribe to requested (or, with ``all_topics``, any) topics now in the graph."""
        if self._writer is None or self._closed:
            return
        graph = dict(self._node.get_topic_names_and_types())
        for name, type_name in self._requested.items():
            if name in self._topics or name in self._skipped:
                continue
            if type_name is None:
                types = graph.get(name)
                if not types:
                    continue
                type_name = types[0]
            self._subscribe(name, type_name)
        if self._all:
            from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
            for name, types in graph.items():
                if (name in self._topics or name in self._skipped or name in self._exclude or
                        (not self._include_hidden and topic_or_service_is_hidden(name))):
                    continue
                self._subscribe(name, types[0])
        if self._timer is not None and not self.pending and not self._all:
            self._timer.cancel()

    def stop(self) -> None:
        """Stop recording and close the bag (same as :meth:`close`)."""
        self.close()

    def close(self) -> None:
        """
        Unsubscribe, write what is held back, the index and metadata.yaml; idempotent.

        Topics subscribed but never received are listed in the metadata with 0 messages.
        """
        if self._closed:
            return
        self._closed = True
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None
        for topic in self._topics.values():
            if topic.subscription is not None:
                try:
                    self._node.destroy_subscription(topic.subscription)
                except Exception:  # noqa: B902 -- e.g. the node is already destroyed
                    pass
                topic.subscription = None
        with self._lock:
            writer = self._writer
            if writer is None:
                return
            self._flush_held()
            for topic in self._topics.values():
                if topic.connection is None:
                    self._connect(topic)
            self._writer = None
            for key, value in self._custom.items():
                writer.set_custom_data(key, value)
            self.stop_wall = time.monotonic()
            writer.close()

    def __enter__(self) -> 'BagRecorder':
        """Start recording."""
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        """Close the bag."""
        self.close()

    # -- internals ----------------------------------------------------------------------------

    def _resolve(self, name: str) -> str:
        if name.startswith('/'):
            return name
        namespace = self._node.get_namespace().rstrip('/')
        return f'{namespace}/{name}'

    def _subscribe(self, name: str, type_name: str) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile
        try:
            msg_class = _message_class(type_name)
            stamped = _is_stamped(type_name, msg_class)
        except (ImportError, AttributeError, ValueError) as err:
            self._skipped[name] = f'type {type_name} not importable: {err}'
            self._node.get_logger().warning(f'not recording {name}: {self._skipped[name]}')
            return
        topic = _Topic(name, normalize_type_name(type_name), stamped)
        self._stamped_topics += stamped
        reliability, durability = self._qos_for(name)
        if stamped and self._time_source == 'header' and not self._keep_history:
            # History from before the recording would land before it, at its old stamps.
            durability = DurabilityPolicy.VOLATILE
        qos = QoSProfile(depth=self._depth, reliability=reliability, durability=durability)
        callback = self._callback(topic)
        self._topics[name] = topic
        topic.subscription = self._node.create_subscription(
            msg_class, name, callback, qos, raw=True)

    def _qos_for(self, name: str):
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
        infos = self._node.get_publishers_info_by_topic(name)
        if not infos:
            return ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE
        best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                          for i in infos)
        latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                      for i in infos)
        return (ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

    def _connect(self, topic: _Topic) -> None:
        """Add the topic's connection to the bag (at its first message, publishers known)."""
        infos = []
        try:
            infos = self._node.get_publishers_info_by_topic(topic.name)
        except Exception:  # noqa: B902 -- the context may be shut down at close
            pass
        offered = [_rosbags_qos(i.qos_profile) for i in infos]
        digest = ''
        for info in infos:
            text = str(getattr(info, 'topic_type_hash', ''))
            if text.startswith('RIHS'):
                digest = text
                break
        digest = digest or type_hash(topic.type)
        try:
            msgdef = message_definition(topic.type)
        except LookupError as err:
            msgdef = ''
            self._node.get_logger().warning(f'{topic.name}: {err}')
        if not msgdef or not digest:
            msgdef, digest = _fallback_definition(topic.type, msgdef, digest)
        topic.connection = self._writer.add_connection(
            topic.name, topic.type, msgdef=msgdef, rihs01=digest,
            offered_qos_profiles=offered)

    def _callback(self, topic: _Topic):
        """Return the raw-message callback of one topic (closure: no lookups per message)."""
        lock = self._lock
        receive_ns = self._receive_ns
        header_mode = self._time_source == 'header'
        stamped = topic.stamped and header_mode

        def on_message(data: bytes) -> None:
            if stamped and len(data) >= 12:
                sec, nsec = (_STAMP_LE if data[1] & 1 else _STAMP_BE).unpack_from(data, 4)
                stamp = sec * 1_000_000_000 + nsec if sec >= 0 else 0
                with lock:
                    if self._latest_ns < stamp:
                        self._latest_ns = stamp
                        if self._held:
                            self._flush_held()
                    self._write(topic, data, stamp)
                return
            now = receive_ns()
            with lock:
                if not header_mode:
                    self._write(topic, data, now)
                elif self._latest_ns >= 0:
                    self._write(topic, data, self._latest_ns)
                elif self._stamped_topics and len(self._held) < MAX_HELD:
                    self._held.append((topic, data, now))
                else:
                    self._write(topic, data, now)

        return on_message

    def _receive_ns(self) -> int:
        return self._node.get_clock().now().nanoseconds

    def _write(self, topic: _Topic, data: bytes, stamp: int) -> None:
        """Write one message; the caller holds the lock."""
        writer = self._writer
        if writer is None:
            return
        if topic.connection is None:
            self._connect(topic)
        writer.write(topic.connection, stamp, data)
        if not topic.count:
            topic.first_message = time.monotonic()
            topic.first_stamp = stamp
        topic.last_stamp = stamp
        topic.count += 1

    def _flush_held(self) -> None:
        held, self._held = self._held, []
        for topic, data, received in held:
            self._write(topic, data, self._latest_ns if self._latest_ns >= 0 else received)
