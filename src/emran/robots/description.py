"""An n-joint robot: a kinematic and inertial description (URDF or MJCF) plus an actuation.

A :class:`Robot` is immutable (Pinocchio's habit: the model is a description, work buffers live
beside it in the objects built from it). Its ``text`` is the description both engines parse:

- the Pinocchio nominal model (:class:`~emran.robots.PinocchioModel`);
- the MuJoCo truth plant (:class:`~emran.robots.RobotPlant`).

For a URDF the text is cleaned once, here: visual and collision elements are dropped (MuJoCo cannot
resolve ``package://`` meshes, and neither engine needs geometry for the dynamics), joints other
than the controlled ones become ``fixed`` (a Panda's fingers), ``<dynamics>``, ``<mimic>``,
``<transmission>`` and ``<gazebo>`` elements are dropped (the actuation states the friction).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emran.robots.actuation import TorqueActuation, VoltageActuation
from emran.robots.parameters import ArmParameters

FORMATS = ("urdf", "mjcf")
_MOVING = ("revolute", "continuous")
_URDF_DROPPED_IN_LINKS = ("visual", "collision")
_URDF_DROPPED_IN_JOINTS = ("dynamics", "mimic", "safety_controller", "calibration")
_URDF_DROPPED_TOP = ("transmission", "gazebo")
_UNREACHED = 1e6  # rad, the limits given to a continuous joint
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_TRIANGLE_TOLERANCE = 1e-9
"""Relative slack of the triangle inequality of the principal moments: a thin disc or rod meets
it with equality, up to the rounding of the decimals in the file."""


def _read_text(source):
    """The text of ``source``: a path to a file, or the XML itself."""
    if isinstance(source, os.PathLike) or (isinstance(source, str)
                                           and not source.lstrip().startswith("<")):
        path = Path(source)
        if not path.is_file():
            raise ValueError(f"path must name an existing file or be XML text, got {source!r}")
        return path.read_text()
    if not isinstance(source, str):
        raise TypeError(f"path must be a str or os.PathLike, got {type(source).__name__}")
    return source


def urdf_moving_joints(text):
    """Names of the revolute and continuous joints of a URDF text, in file order."""
    root = _parse(text, "urdf")
    return tuple(j.get("name") for j in root.findall("joint") if j.get("type") in _MOVING)


def urdf_joint_damping(text, joints):
    """The ``<dynamics damping>`` of each named joint of a URDF text (0 where absent), N m s/rad."""
    root = _parse(text, "urdf")
    damping = {}
    for joint in root.findall("joint"):
        dynamics = joint.find("dynamics")
        damping[joint.get("name")] = float(dynamics.get("damping", 0.0)) if dynamics is not None \
            else 0.0
    return tuple(damping[name] for name in joints)


def clean_urdf(text, joints):
    """The URDF ``text`` with geometry dropped, every moving joint not in ``joints`` fixed and the
    continuous ones of ``joints`` made revolute."""
    root = _parse(text, "urdf")
    for link in root.findall("link"):
        for tag in _URDF_DROPPED_IN_LINKS:
            for element in link.findall(tag):
                link.remove(element)
    for joint in root.findall("joint"):
        for tag in _URDF_DROPPED_IN_JOINTS:
            for element in joint.findall(tag):
                joint.remove(element)
        if joint.get("type") != "fixed" and joint.get("name") not in joints:
            joint.set("type", "fixed")
            for element in joint.findall("limit") + joint.findall("axis"):
                joint.remove(element)
        elif joint.get("type") == "continuous":
            # Pinocchio gives a continuous joint two coordinates (cos, sin): make it a revolute
            # joint whose limits are never reached, one angle in both engines
            joint.set("type", "revolute")
            for element in joint.findall("limit"):
                joint.remove(element)
            ET.SubElement(joint, "limit", lower=repr(-_UNREACHED), upper=repr(_UNREACHED),
                          effort="0", velocity="0")
    for tag in _URDF_DROPPED_TOP:
        for element in root.findall(tag):
            root.remove(element)
    return ET.tostring(root, encoding="unicode")


def _parse(text, fmt):
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"path: not a well-formed {fmt.upper()} document ({exc})") from None
    expected = "robot" if fmt == "urdf" else "mujoco"
    if root.tag != expected:
        raise ValueError(f"path: a {fmt.upper()} document's root must be <{expected}>, got "
                         f"<{root.tag}>")
    return root


def _number(text, where):
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: expected a number, got {text!r}") from None


def check_inertia(where, mass, tensor):
    """Refuse, with a ValueError naming ``where`` (the link or body), a ``mass`` (kg) and an
    inertia ``tensor`` (3 x 3, kg m^2) that no rigid body has: a non-finite or negative mass, a
    non-finite tensor, a mass without a positive definite tensor, principal
    moments that break the triangle inequality (each at most the sum of the other two), or a
    massless body with inertia. A massless body without inertia (a frame) is accepted.

    >>> check_inertia("link 'a'", 1.0, np.diag([0.1, 0.1, 0.3]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: link 'a': inertia must satisfy the triangle inequality of the principal ...
    """
    if not np.isfinite(mass) or mass < 0:
        raise ValueError(f"{where}: mass must be a finite number >= 0 kg, got {mass}")
    tensor = np.asarray(tensor, dtype=float)
    if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)):
        raise ValueError(f"{where}: inertia must be a finite 3 x 3 tensor, got "
                         f"{tensor.tolist()}")
    if mass == 0:
        if np.any(tensor != 0):
            raise ValueError(f"{where}: a massless link must have no inertia, got "
                             f"{tensor.tolist()} kg m^2")
        return
    moments = np.linalg.eigvalsh(tensor)
    if not moments[0] > 0:
        raise ValueError(f"{where}: inertia must be positive definite for a mass of {mass} kg, "
                         f"got principal moments {moments.tolist()} kg m^2")
    if moments[2] > (moments[0] + moments[1]) + _TRIANGLE_TOLERANCE * moments.sum():
        raise ValueError(f"{where}: inertia must satisfy the triangle inequality of the "
                         f"principal moments (each <= the sum of the other two), got "
                         f"{moments.tolist()} kg m^2")


def check_urdf_dynamics(root, joints):
    """Refuse a URDF (its parsed ``root``) whose dynamics no engine can build: a link's
    ``<inertial>`` that :func:`check_inertia` refuses, or a controlled joint (of ``joints``)
    that moves no mass (its column of the inertia matrix would be zero: g = inf). Every
    ValueError names the link or joint, the quantity and the expectation."""
    masses = {}
    for link in root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        if inertial is None:
            masses[name] = 0.0
            continue
        where = f"link {name!r}"
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:
            raise ValueError(f"{where}: <inertial> must give <mass value=...>")
        masses[name] = _number(mass.get("value"), f"{where}: mass")
        inertia = inertial.find("inertia")
        if inertia is None:
            raise ValueError(f"{where}: <inertial> must give <inertia ixx=... izz=...>")
        i = {k: _number(inertia.get(k, "0"), f"{where}: inertia {k}") for k in _INERTIA}
        check_inertia(where, masses[name], [[i["ixx"], i["ixy"], i["ixz"]],
                                            [i["ixy"], i["iyy"], i["iyz"]],
                                            [i["ixz"], i["iyz"], i["izz"]]])
    children: dict = {}
    child_of = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise ValueError(f"joint {joint.get('name')!r}: must name its <parent> and <child> "
                             f"links")
        children.setdefault(parent.get("link"), []).append(child.get("link"))
        child_of[joint.get("name")] = child.get("link")
    for name in joints:
        moved, todo, seen = 0.0, [child_of[name]], set()
        while todo:  # the links downstream of the joint (a URDF is a tree; seen guards a loop)
            link = todo.pop()
            if link in seen:
                continue
            seen.add(link)
            moved += masses.get(link, 0.0)
            todo += children.get(link, [])
        if not moved > 0:
            raise ValueError(f"joint {name!r}: moves no mass (the links after it are massless),"
                             f" so its inertia is zero; expected a link with a mass > 0 after it")


def _urdf_child_links(text):
    """{joint name: child link name} of a URDF text."""
    root = _parse(text, "urdf")
    return {j.get("name"): j.find("child").get("link") for j in root.findall("joint")}


@dataclass(frozen=True)
class Robot:
    """An n-joint arm: its description text, the controlled joints, their actuation.

    Build one with :meth:`from_urdf` or :meth:`from_mjcf` (or :func:`emran.robots.load` for the
    built-in ones); the constructor takes the already cleaned text.

    Attributes
    ----------
    name : str
    text : str, the cleaned URDF or MJCF.
    format : {"urdf", "mjcf"}
    joints : tuple of str, the controlled joints in kinematic order (n).
    actuation : VoltageActuation or TorqueActuation, with n joints.
    flange : str, the link (URDF) or body (MJCF) where a payload is carried.
    home : (n,) rad, the posture the references start from and return to.
    q_limits : ((low, high), ...) rad per joint, where the references stay.
    source : str, where the description and the parameters come from.
    analytic : ArmParameters or None, the same arm as closed-form 2-link parameters when it has
        them (the 2-link built-ins): :mod:`emran.robots.implementation` then models and
        simulates it with the analytic model and plant, which the tests check against
        Pinocchio and MuJoCo on this description.
    """

    name: str
    text: str
    format: str
    joints: tuple
    actuation: VoltageActuation | TorqueActuation
    flange: str
    home: tuple
    q_limits: tuple
    source: str = ""
    analytic: ArmParameters | None = None

    def __post_init__(self):
        if self.format not in FORMATS:
            raise ValueError(f"format must be one of {FORMATS}, got {self.format!r}")
        if not isinstance(self.actuation, VoltageActuation | TorqueActuation):
            raise TypeError("actuation must be a VoltageActuation or a TorqueActuation, got "
                            f"{type(self.actuation).__name__}")
        joints = tuple(str(j) for j in self.joints)
        n = len(joints)
        if n == 0 or len(set(joints)) != n:
            raise ValueError(f"joints must name distinct joints, got {joints}")
        if self.actuation.n_joints != n:
            raise ValueError(f"actuation must have {n} joints (one per joint of {joints}), got "
                             f"{self.actuation.n_joints}")
        home = np.asarray(self.home, dtype=float)
        limits = np.asarray(self.q_limits, dtype=float)
        if home.shape != (n,) or not np.all(np.isfinite(home)):
            raise ValueError(f"home must be {n} finite angles, got {self.home!r}")
        if limits.shape != (n, 2) or not np.all(np.isfinite(limits)) or np.any(
                limits[:, 0] >= limits[:, 1]):
            raise ValueError(f"q_limits must be {n} pairs (low, high) with low < high, got "
                             f"{self.q_limits!r}")
        if np.any(home < limits[:, 0]) or np.any(home > limits[:, 1]):
            raise ValueError(f"home must lie inside q_limits, got {home}")
        if self.analytic is not None and not (isinstance(self.analytic, ArmParameters)
                                              and n == 2):
            raise ValueError(f"analytic must be None or, for a 2-joint robot, its ArmParameters; "
                             f"got {type(self.analytic).__name__} for {n} joints")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "home", tuple(float(v) for v in home))
        object.__setattr__(self, "q_limits", tuple((float(a), float(b)) for a, b in limits))

    @property
    def n_joints(self):
        """Number n of controlled joints."""
        return len(self.joints)

    @property
    def kind(self):
        """``"voltage"`` or ``"torque"``."""
        return self.actuation.kind

    @classmethod
    def from_urdf(cls, path, actuation, joints=None, flange=None, name=None, home=None,
                  q_limits=None, source=""):
        """A robot from a URDF file (or text) and its actuation.

        Parameters
        ----------
        path : str or os.PathLike, a ``.urdf`` file or the URDF text.
        actuation : VoltageActuation or TorqueActuation, one entry per controlled joint.
        joints : sequence of str, optional; default every revolute/continuous joint in file order.
            The others are fixed.
        flange : str, optional, the link carrying a payload; default the child link of the last
            controlled joint.
        name : str, optional; default the URDF's robot name.
        home : (n,), optional; default 0 clipped into the limits.
        q_limits : (n, 2), optional; default the URDF's ``<limit>`` (continuous joints: +-pi).

        Examples
        --------
        >>> from emran.robots import load
        >>> robot = load("puma560")
        >>> robot.n_joints, robot.kind, robot.format
        (6, 'voltage', 'urdf')
        """
        text = _read_text(path)
        root = _parse(text, "urdf")
        moving = urdf_moving_joints(text)
        if not moving:
            raise ValueError("path: the URDF has no revolute or continuous joint to control")
        joints = moving if joints is None else tuple(joints)
        if not joints:
            raise ValueError(f"joints must name at least one of the URDF's joints {moving}")
        unknown = [j for j in joints if j not in moving]
        if unknown:
            raise ValueError(f"joints must be revolute or continuous joints of the URDF, unknown: "
                             f"{unknown}")
        # the inertials checked before either engine builds a model from them (a NaN mass
        # gives f = nan, a massless joint g = inf, with no word of which link)
        check_urdf_dynamics(root, joints)
        links = {link.get("name") for link in root.findall("link")}
        flange = _urdf_child_links(text)[joints[-1]] if flange is None else flange
        if flange not in links:
            raise ValueError(f"flange must name a link of the URDF, got {flange!r}")
        if q_limits is None:
            limits = {}
            for joint in root.findall("joint"):
                limit = joint.find("limit")
                if joint.get("type") == "revolute" and limit is not None:
                    limits[joint.get("name")] = (float(limit.get("lower", -np.pi)),
                                                 float(limit.get("upper", np.pi)))
            q_limits = [limits.get(j, (-np.pi, np.pi)) for j in joints]
        if home is None:
            home = np.clip(0.0, *np.asarray(q_limits, dtype=float).T)
        return cls(name=name or root.get("name", "robot"), text=clean_urdf(text, joints),
                   format="urdf", joints=joints, actuation=actuation, flange=flange, home=home,
                   q_limits=q_limits, source=source)

    @classmethod
    def from_mjcf(cls, path, actuation, joints=None, flange=None, name=None, home=None,
                  q_limits=None, source=""):
        """A robot from an MJCF file (or text): hinge joints, explicit inertials.

        Actuators, joint armature, damping and friction loss in the file are ignored: the
        actuation gives them (both engines are set from it). Arguments as for :meth:`from_urdf`
        (``flange`` names a body; default the body of the last joint).

        Examples
        --------
        >>> xml = '''<mujoco><worldbody><body name="a"><joint name="j1" axis="0 1 0"/>
        ...   <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        ...   </body></worldbody></mujoco>'''
        >>> Robot.from_mjcf(xml, TorqueActuation(1, torque_limits=10.0)).flange
        'a'
        """
        import mujoco

        text = _read_text(path)
        _parse(text, "mjcf")
        try:
            model = mujoco.MjModel.from_xml_string(text)
        except ValueError as exc:
            # on one line: MuJoCo puts the element it refused on a line of its own
            raise ValueError(f"path: MuJoCo cannot compile the MJCF "
                             f"({' '.join(str(exc).split())})") from None
        hinges = tuple(model.joint(i).name for i in range(model.njnt)
                       if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE)
        if not hinges:
            raise ValueError("path: the MJCF has no hinge joint to control")
        # MuJoCo's compiler refuses a NaN, negative or zero mass or inertia of a moving body
        # and the triangle inequality; an infinite one it takes, so it is refused here
        for body in range(1, model.nbody):
            check_inertia(f"body {model.body(body).name!r}", float(model.body_mass[body]),
                          np.diag(model.body_inertia[body]))
        joints = hinges if joints is None else tuple(joints)
        if not joints:
            raise ValueError(f"joints must name at least one of the MJCF's hinges {hinges}")
        unknown = [j for j in joints if j not in hinges]
        if unknown:
            raise ValueError(f"joints must be hinge joints of the MJCF, unknown: {unknown}")
        if model.njnt != len(joints):
            raise ValueError("path: every joint of the MJCF must be a controlled hinge (got "
                             f"{model.njnt} joints for {len(joints)} controlled)")
        if flange is None:
            flange = model.body(model.jnt_bodyid[model.joint(joints[-1]).id]).name
        if q_limits is None:
            q_limits = []
            for j in joints:
                jid = model.joint(j).id
                limited = bool(model.jnt_limited[jid])
                q_limits.append(tuple(model.jnt_range[jid]) if limited else (-np.pi, np.pi))
        if home is None:
            home = np.clip(0.0, *np.asarray(q_limits, dtype=float).T)
        return cls(name=name or model.names.split(b"\x00")[0].decode() or "robot", text=text,
                   format="mjcf", joints=joints, actuation=actuation, flange=flange, home=home,
                   q_limits=q_limits, source=source)
