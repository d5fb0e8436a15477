"""The controlled hybrid system of a model file: its definition, loader and properness check."""
