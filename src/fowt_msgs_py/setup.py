from setuptools import find_packages, setup

package_name = "fowt_msgs_py"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["fastdds_local.xml", "fastdds_udp.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="FOWT simulator developers",
    maintainer_email="fowt-sim@example.org",
    description="FOWT simulator interface: topics, QoS, units, conversions.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
