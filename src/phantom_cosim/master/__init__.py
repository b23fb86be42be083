"""A generic SSP 1.0 co-simulation master on fmpy: it knows nothing of the PHANToM.

``ssp/`` reads and checks an .ssp; ``parameters`` and ``units`` give values their types,
ranges and units; ``instances`` holds the FMU instances and their logs, ``exchange`` (and the
native ``step_plan``) moves the signals at a communication point; ``execution`` steps on the
``grid``, hands each point to ``observers``, is paced by ``pacing`` and stopped by
``stopping``; ``run`` makes one call of it, ``results`` is what a run gives; ``single_fmu``
drives one FMU alone; ``interop`` runs an .ssp under other masters (fmpy's simulate_ssp,
libcosim).
"""
