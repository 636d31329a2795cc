// Umbrella header of the HAL interfaces: Camera, Imu (attitude source), Rangefinder, FcuLink,
// and the rtos_shim Clock every HAL implementation stamps its samples with.
#pragma once
#include "hal/interfaces/camera.h"
#include "hal/interfaces/fcu_link.h"
#include "hal/interfaces/imu.h"
#include "hal/interfaces/rangefinder.h"
#include "rtos_shim/clock/clock.h"
