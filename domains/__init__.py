"""Domains of our own, each knowledge plus a world implementing icarus.env.Environment."""
