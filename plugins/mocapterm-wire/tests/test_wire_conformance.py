"""mocapterm's conformance kit on the wire renderer: all a renderer plugin needs to run it."""

from mocapterm.testing import RendererConformance


class TestWireConformance(RendererConformance):
    renderer_name = "wire"
