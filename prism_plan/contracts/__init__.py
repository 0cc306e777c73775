"""The plug-in contracts: the protocols planners, world models and policies implement, the
entry-point registry that finds them, and the capability checks a run makes before it starts."""
