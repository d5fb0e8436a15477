"""The maze world: maze files and loaders, sensing, the memory of walls seen and the cost-to-go."""
