rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - eval_0_tmp21181.mcap
  duration:
    nanoseconds: 3550000000
  starting_time:
    nanoseconds_since_epoch: 1797301741559062114
  message_count: 864
  topics_with_message_count:
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/scenario
      type: sa_qd_msgs/msg/Scenario
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1ba51e5fc8f42b1f26b9c91e658204f6ab616f10f342f4bfeb718268ba26d5b3
    message_count: 1
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/result
      type: sa_qd_msgs/msg/EvaluationResult
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_318b9edc584157c6caf4466e85918f5a52d4a521018fd4ec6c80e20ade72c416
    message_count: 1
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 143
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 143
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/ee_pose
      type: geometry_msgs/msg/PoseStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
    message_count: 143
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/scene
      type: sa_qd_msgs/msg/Scene
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_bbd2e5a468a6ea1338e867194be258be10580c90a975d215e2438ca247dca401
    message_count: 1
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/episode_start
      type: sa_qd_msgs/msg/EpisodeStart
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9cd37f1e6fbb8198c812a042b9876cfafe41803b69fc139a58a3f59adab68755
    message_count: 1
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/cmd_vel
      type: geometry_msgs/msg/Twist
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
    message_count: 143
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/human/cmd_vel
      type: geometry_msgs/msg/Twist
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
    message_count: 143
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/belief
      type: sa_qd_msgs/msg/Belief
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_fbd151b443c6a7407b83fef0a05d4af417c3119c0a17375e45569056901f238e
    message_count: 144
  - topic_metadata:
      name: /sa_qd/workers/tmp21181/episode_ack
      type: sa_qd_msgs/msg/EpisodeAck
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f5d467fe66e843438345d98b5dd3561f85731992ebe945d55480df259c3cfe12
    message_count: 1
  compression_format: ''
  compression_mode: ''
  files:
  - path: eval_0_tmp21181.mcap
    starting_time:
      nanoseconds_since_epoch: 1797301741559062114
    duration:
      nanoseconds: 3550000000
    message_count: 864
  custom_data:
    sa_qd.format: sa-qd-evaluation-1
    sa_qd.policy: blend-timid-direct
    sa_qd.worker_id: tmp21181
    sa_qd.run_id: adhoc
    sa_qd.evaluation_id: '0'
    sa_qd.options: '{"rate_hz": 40.0, "sim": "kinematic", "record": true, "compression":
      "zstd", "tick_timeout_s": 5.0, "ready_timeout_s": 10.0, "policy": ""}'
    sa_qd.scenario: '{"goals": [[0.125, 0.15]], "human_goal": 0, "disturbances": [0.0,
      0.0, 0.0, 0.0, 0.0], "obstacle": {"x": 0.125, "y": 0.05, "radius": 0.03}}'
    sa_qd.tick_latency_ms: '{"median": 0.4455759990378283, "p95": 1.7939310000656405,
      "max": 7.462059000317822, "ticks": 143}'
  ros_distro: rosbags
