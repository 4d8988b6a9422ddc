// Templated camera projection; included by camera.h only.
#pragma once
