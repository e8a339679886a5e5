"""Sequences of frames: grains, contacts, the strong network and force chains followed in time.

A DEM run dumps its contacts every few thousand steps, a photoelastic experiment images its
packing frame after frame: :func:`track` reads such a sequence once, streaming (any iterable of
``(label, packing, contacts, forces)``, e.g. ``granet.io.iter_frames``), and returns a
:class:`Tracking` with the contacts made, kept and broken per frame, the lifetime of every
contact (and its Kaplan–Meier survival function, censored at the ends of the sequence), the
autocorrelation of kept contacts' forces, the persistence of the strong network, force chains
matched from frame to frame with their lifetimes, and the frames where the network rearranges.

Provenance: the strong/weak split (Radjai et al. 1998), the Peters et al. (2005) chains and the
Kaplan–Meier estimator are the literature's (cited where used); the matching of grains by
position, of chains by overlap, the wall-contact keys and the rearrangement rule are granet's
own, documented in :func:`track`.
"""

from ._track import Tracking, track

__all__ = ["track", "Tracking"]
