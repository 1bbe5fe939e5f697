"""What the notebooks show: figures on axes the caller owns, the block diagram, the slider explorer."""
