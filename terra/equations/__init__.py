"""The paper's equations as pure numpy functions of SI base units.

One module per physical sub-problem, one function per equation, each citing
Fujimoto (1977) by equation number:

- :mod:`~terra.equations.soil` — shear strength on the contact (eq. 1);
- :mod:`~terra.equations.rigid_wheel` — rigid wheel on yielding soil (eqs. 6–11);
- :mod:`~terra.equations.hard_ground` — the tire on rigid ground (eqs. 12–16);
- :mod:`~terra.equations.elastic_tire` — the elastic tire on yielding soil (eqs. 17–30);
- :mod:`~terra.equations.cone_index` — q from the cone index (eq. 31);
- :mod:`~terra.equations.cone_index_models` — the empirical cone-index models
  (Wismer–Luth, Brixius, VTI, Turnage), beside the paper's.

Private helpers shared among them live in ``_tools`` (numerically careful forms) and
``_solve`` (the vectorised root finder). ``_compiled`` repeats the model as one numba
kernel per case, the fast engine of :func:`terra.predict`, checked against these
functions. Nothing here knows about units or files.
"""
