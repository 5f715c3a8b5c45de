"""Editing a nested config (dicts and lists) by key path, for the config tests."""


def set_key(node, path, value) -> None:
    """Set ``node[path[0]][path[1]]...[path[-1]] = value`` in place (keys or list indices)."""
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
