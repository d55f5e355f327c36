rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 47100000000
  files:
  - duration:
      nanoseconds: 47100000000
    message_count: 945
    path: slalom_demonstration_ros2_db3.db3
    starting_time:
      nanoseconds_since_epoch: 1704067200000000000
  message_count: 945
  relative_file_paths:
  - slalom_demonstration_ros2_db3.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 472
    topic_metadata:
      name: /ir
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float32MultiArray
      type_description_hash: 
        RIHS01_0599f6f85b4bfca379873a0b4375a0aca022156bd2d7021275d116ed1fa8bfe0
  - message_count: 472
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
  version: 9
