# LCM types: being written.
