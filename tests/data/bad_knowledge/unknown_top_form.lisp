(import os)
