"""Rotations between dq frames of the sine-based Park convention of :mod:`.dfig`.

In that convention a vector fixed in space, seen from a frame rotating at ``omega``, obeys
``dx_q/dt = -omega x_d``, ``dx_d/dt = omega x_q`` (the rotation terms of the machine equations).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["rotate"]


def rotate(d, q, theta):
    """Components ``(d', q')`` of the vector ``(d, q)`` in a frame advanced by ``theta``.

    ``d' = d cos(theta) + q sin(theta)``, ``q' = q cos(theta) - d sin(theta)``;
    ``rotate(*rotate(d, q, theta), -theta) == (d, q)``.

    Parameters
    ----------
    d, q : CasADi expression or float
        Components in the original frame (any unit).
    theta : CasADi expression or float
        Angle by which the new frame leads the original one (rad, electrical).

    Returns
    -------
    d, q : same type
    """
    c, s = ca.cos(theta), ca.sin(theta)
    return d * c + q * s, q * c - d * s
