rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 38700000000
  files:
  - duration:
      nanoseconds: 38700000000
    message_count: 3881
    path: l_demonstration_ros2_mcap.mcap
    starting_time:
      nanoseconds_since_epoch: 1704067200000000000
  message_count: 3881
  relative_file_paths:
  - l_demonstration_ros2_mcap.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 388
    topic_metadata:
      name: /ir0
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir1
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir2
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir3
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir4
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir5
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir6
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /ir7
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: 
        RIHS01_9430b1915b94d4268ff903679e8ecd09b6a67d331bd028738ec1eeb592891ebd
  - message_count: 388
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  - message_count: 1
    topic_metadata:
      name: /wheel_base
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 388
    topic_metadata:
      name: /odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  version: 9
