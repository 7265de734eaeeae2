"""Readers for the mesh file formats shadelab parses itself (OBJ with MTL, OFF, PLY, STL)."""
