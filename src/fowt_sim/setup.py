from glob import glob

from setuptools import find_packages, setup

package_name = "fowt_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # the OpenFAST deck of --plant openfast (decks/itibarge/<case or shared files>/...)
    package_data={package_name: ["params/*.yaml", "decks/*/*.md", "decks/*/*/*", "decks/*/*/*/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/params", glob(package_name + "/params/*.yaml")),
        ("share/" + package_name + "/foxglove", glob("foxglove/*.json")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "PyYAML", "mcap", "mcap-ros2-support", "tqdm",
                      "threadpoolctl"],
    zip_safe=False,
    maintainer="FOWT simulator developers",
    maintainer_email="fowt-sim@example.org",
    description="Control-oriented FOWT model core, plant and disturbance nodes, MCAP tools.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = fowt_sim.nodes.plant_node:main",
            "disturbance = fowt_sim.nodes.disturbance_node:main",
            "recorder = fowt_sim.nodes.recorder_node:main",
            "replayer = fowt_sim.nodes.replayer_node:main",
        ],
    },
)
