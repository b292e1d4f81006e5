"""A small builder for node trees: maths on sockets without naming every node.

Each helper takes sockets or plain values; a plain value is set as the input's default.
"""

import bpy


class NodeBuilder:
    def __init__(self, tree):
        self.tree = tree
        self._column = 0

    def node(self, bl_idname, inputs=None, **props):
        n = self.tree.nodes.new(bl_idname)
        for key, value in props.items():
            setattr(n, key, value)
        n.location = (self._column * 180.0, -(len(self.tree.nodes) % 12) * 120.0)
        self._column += 1
        for index, value in (inputs or {}).items():
            self.set_input(n.inputs[index], value)
        return n

    def set_input(self, socket, value):
        if value is None:
            return
        if hasattr(value, "is_output") or hasattr(value, "links"):
            self.tree.links.new(value, socket)
        else:
            if isinstance(value, (tuple, list)) and len(value) == 3 and len(socket.default_value) == 4:
                value = tuple(value) + (1.0,)
            socket.default_value = value

    def link(self, from_socket, to_socket):
        self.tree.links.new(from_socket, to_socket)

    # ---- scalar and vector maths --------------------------------------------------------

    def math(self, operation, a, b=None, c=None, clamp=False):
        n = self.node("ShaderNodeMath", operation=operation, use_clamp=clamp)
        for i, v in enumerate((a, b, c)):
            self.set_input(n.inputs[i], v)
        return n.outputs[0]

    def add(self, a, b):
        return self.math("ADD", a, b)

    def sub(self, a, b):
        return self.math("SUBTRACT", a, b)

    def mul(self, a, b, clamp=False):
        return self.math("MULTIPLY", a, b, clamp=clamp)

    def div(self, a, b):
        return self.math("DIVIDE", a, b)

    def maximum(self, a, b):
        return self.math("MAXIMUM", a, b)

    def minimum(self, a, b):
        return self.math("MINIMUM", a, b)

    def power(self, a, b):
        return self.math("POWER", a, b)

    def saturate(self, a):
        return self.math("ADD", a, 0.0, clamp=True)

    def vmath(self, operation, a, b=None, scale=None):
        n = self.node("ShaderNodeVectorMath", operation=operation)
        self.set_input(n.inputs[0], a)
        if b is not None:
            self.set_input(n.inputs[1], b)
        if scale is not None:
            self.set_input(n.inputs["Scale"], scale)
        return n.outputs["Value"] if operation in ("DOT_PRODUCT", "LENGTH", "DISTANCE") else n.outputs["Vector"]

    def scale(self, vector, factor):
        return self.vmath("SCALE", vector, scale=factor)

    def mix_colour(self, factor, a, b, blend="MIX", clamp_factor=False):
        """lerp(a, b, factor) on colours (or another blend mode)."""
        n = self.node("ShaderNodeMix", data_type="RGBA", blend_type=blend, clamp_factor=clamp_factor)
        self.set_input(n.inputs["Factor"], factor)
        self.set_input(n.inputs[6], a)
        self.set_input(n.inputs[7], b)
        return n.outputs[2]

    def multiply_colour(self, a, b):
        return self.mix_colour(1.0, a, b, blend="MULTIPLY", clamp_factor=True)

    def call(self, group, *inputs):
        """A node of `group` (a node group) with its inputs in order: its first output, or all
        of them when it has several."""
        n = self.node("ShaderNodeGroup", node_tree=group)
        for i, v in enumerate(inputs):
            self.set_input(n.inputs[i], v)
        return n.outputs[0] if len(n.outputs) == 1 else n.outputs


def group_socket(tree, name, in_out, socket_type, default=None, minimum=None, maximum=None,
                 description=""):
    """Adds a socket to a node group's interface."""
    s = tree.interface.new_socket(name, in_out=in_out, socket_type=socket_type)
    if description:
        s.description = description
    if default is not None and hasattr(s, "default_value"):
        if isinstance(default, (tuple, list)) and socket_type == "NodeSocketColor":
            default = tuple(default) + (1.0,) * (4 - len(default))
        s.default_value = default
    if minimum is not None and hasattr(s, "min_value"):
        s.min_value = minimum
    if maximum is not None and hasattr(s, "max_value"):
        s.max_value = maximum
    return s


def modifier_group(name, is_current):
    """The Geometry Nodes modifier group `name` and whether it still needs building: the existing
    group when `is_current(group)` holds; otherwise that group emptied in place (so the
    modifiers that use it keep it) or a new one, with its Geometry input and output."""
    group = bpy.data.node_groups.get(name)
    if group is not None and group.bl_idname == "GeometryNodeTree":
        if is_current(group):
            return group, False
        group.nodes.clear()
        group.interface.clear()
    else:
        group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    group.is_modifier = True
    group_socket(group, "Geometry", "INPUT", "NodeSocketGeometry")
    group_socket(group, "Geometry", "OUTPUT", "NodeSocketGeometry")
    return group, True
