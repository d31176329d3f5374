"""Paper units (model core) <-> SI units and radians (ROS messages, REP 103): multiply a paper
value by the factor to get SI, divide an SI value to get the paper's."""

import math

DEG_TO_RAD = math.pi / 180.0
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
KNM_TO_NM = 1000.0
NS = 1_000_000_000          # nanoseconds per second: stamps are integer ns


def rad_to_deg(value):
    return value / DEG_TO_RAD


def rad_s_to_rpm(value):
    return value / RPM_TO_RAD_S


def nm_to_knm(value):
    return value / KNM_TO_NM
