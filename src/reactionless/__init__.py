"""reactionless: image-space RRT planning of reactionless visual servoing."""
