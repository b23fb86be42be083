"""The PHANToM application on the master: ``roles`` (which component is the planner, the
controller, the plant), ``task_parameters``, ``scenario`` (waypoint tasks), ``metrics``,
``plots``, ``reference`` (the loop without FMUs), ``crosscheck``, ``runs`` (independent runs,
serial or on Dask), ``sweep``, ``tune`` and the command line, ``cli``."""
