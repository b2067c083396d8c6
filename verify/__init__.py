"""Rigorous dual certificates and tightness studies (builds on npoint)."""
