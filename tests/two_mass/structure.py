"""What the two test FMUs add to pythonfmu's model description: each output's direct
dependencies in ``ModelStructure`` (pythonfmu writes none, so every output would depend on
every input). Packed into each FMU as a project file; nothing here knows of hydrocosim."""


def declare_dependencies(root, names, feedthrough):
    """Set ``dependencies`` on each ``Outputs/Unknown`` of ``root`` from ``feedthrough``
    (output -> inputs); ``names`` are the variables in model-description order."""
    for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
        inputs = feedthrough[names[int(unknown.get("index")) - 1]]
        unknown.set("dependencies", " ".join(str(names.index(n) + 1) for n in inputs))
    return root
