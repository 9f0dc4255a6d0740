"""The simulation environment: terrain scene, batched pedestrians, PACER+ observations, rewards."""
