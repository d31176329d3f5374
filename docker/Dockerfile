# FOWT simulator on ROS 2 Jazzy: the colcon workspace built, `ros2 run` / `ros2 launch` ready.
#
#   docker build -f docker/Dockerfile -t fowt-sim .          (from the repository root)
#   docker run --rm -it fowt-sim ros2 launch fowt_control fowt.launch.py mode:=fast duration:=60
#
# ros:jazzy is ros-base on Ubuntu 24.04: rclpy, launch, launch_ros and common_interfaces
# (geometry, sensor, std, rosgraph, diagnostic msgs) are already there.
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# numerical and plotting deps from Ubuntu; mcap (the recorder's file format), python-control
# (root loci) and fatpack (the DELs' rainflow count) from PyPI.
# Ubuntu 24.04 marks the system Python as externally managed, hence the flag.
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        python3-numpy python3-scipy python3-yaml python3-matplotlib python3-jinja2 python3-tqdm python3-pip python3-pytest \
    && pip3 install --no-cache-dir --break-system-packages mcap mcap-ros2-support control \
        pyarrow "dask[distributed]" tqdm fatpack \
    && rm -rf /var/lib/apt/lists/*

# ros2_ws/src holds symlinks to ../../src/<pkg>; copy the real trees to the same places so
# the links resolve inside the image as they do in the repository
WORKDIR /fowt
COPY src/ src/
COPY ros2_ws/ ros2_ws/

WORKDIR /fowt/ros2_ws
RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_direct- \
    && rm -rf build log

# every shell (entrypoint and `docker exec bash`) sees the workspace
RUN echo 'source /fowt/ros2_ws/install/setup.bash' >> /etc/bash.bashrc
COPY docker/entrypoint.sh /fowt_entrypoint.sh
RUN chmod +x /fowt_entrypoint.sh

# safe default: discovery stays inside the container's host; see docker/README.md for a rig
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    ROS_DOMAIN_ID=42 \
    PYTHONUNBUFFERED=1

WORKDIR /data
ENTRYPOINT ["/fowt_entrypoint.sh"]
CMD ["bash"]
